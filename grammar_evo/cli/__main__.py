"""``python -m grammar_evo.cli``: the command line."""

from grammar_evo.cli import main

raise SystemExit(main())
