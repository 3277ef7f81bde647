"""The project's design problems (gridshell, pillow, the scalable family, a toy) and their saved
meshes. Each is registered in ``pyproject.toml`` under the entry-point group
``grammar_evo.problems``; build one with :func:`grammar_evo.design.registry.get_problem`."""
