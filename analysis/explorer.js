// The design explorer of a report (analysis/interactive.py embeds this file and its data).
// A scatter plot of two objectives and the parallel coordinates of every valid design, both
// filtered by the metric ranges typed in; pointing at a design shows its panel (pictures and
// metrics), clicking keeps it there. Plain DOM and SVG, nothing loaded from anywhere.
(function () {
  "use strict";
  var root = document.currentScript.parentNode;
  var data = JSON.parse(root.querySelector("script.explorer-data").textContent);
  var NS = "http://www.w3.org/2000/svg";
  var objectives = data.objectives;
  var designs = data.designs.filter(function (d) { return d.valid; });
  var ranges = {};
  var pinned = null;

  function el(tag, attrs, parent) {
    var node = document.createElementNS(NS, tag);
    Object.keys(attrs || {}).forEach(function (k) { node.setAttribute(k, attrs[k]); });
    if (parent) { parent.appendChild(node); }
    return node;
  }
  function html(tag, text, parent) {
    var node = document.createElement(tag);
    if (text !== undefined) { node.textContent = text; }
    if (parent) { parent.appendChild(node); }
    return node;
  }
  function label(name) {
    var unit = data.units[name];
    return unit ? name + " [" + unit + "]" : name;
  }
  function fmt(v) {
    // 4 significant digits, trailing zeros dropped (as Python's "{:.4g}" mostly does)
    return (v === null || v === undefined) ? "" : String(parseFloat(Number(v).toPrecision(4)));
  }
  function extent(name) {
    var values = designs.map(function (d) { return d.metrics[name]; });
    var lo = Math.min.apply(null, values), hi = Math.max.apply(null, values);
    return lo === hi ? [lo - 0.5, hi + 0.5] : [lo, hi];
  }
  function padded(name) {  // a margin so that points and their ids stay inside the plot
    var span = extent(name), m = 0.06 * (span[1] - span[0]);
    return [span[0] - m, span[1] + m];
  }
  function shown(d) {
    return objectives.every(function (name) {
      var r = ranges[name], v = d.metrics[name];
      return (r.min === null || v >= r.min) && (r.max === null || v <= r.max);
    });
  }

  // filters: one min / max pair per objective
  var filters = root.querySelector(".explorer-filters");
  objectives.forEach(function (name) {
    ranges[name] = {min: null, max: null};
    var span = extent(name);
    var row = html("label", label(name) + " from ", filters);
    ["min", "max"].forEach(function (end, k) {
      if (k === 1) { row.appendChild(document.createTextNode(" to ")); }
      var input = html("input", undefined, row);
      input.type = "number";
      input.step = "any";
      input.placeholder = fmt(span[k]);
      input.dataset.metric = name;
      input.dataset.end = end;
      input.addEventListener("input", function () {
        ranges[name][end] = input.value === "" ? null : Number(input.value);
        draw();
      });
    });
  });
  var count = root.querySelector(".explorer-count");
  var xSelect = root.querySelector("select.explorer-x");
  var ySelect = root.querySelector("select.explorer-y");
  objectives.forEach(function (name, k) {
    [xSelect, ySelect].forEach(function (select) {
      var option = html("option", label(name), select);
      option.value = name;
    });
  });
  xSelect.value = objectives[0];
  ySelect.value = objectives[Math.min(1, objectives.length - 1)];
  xSelect.addEventListener("change", draw);
  ySelect.addEventListener("change", draw);

  // the panel of one design
  var panel = root.querySelector(".explorer-panel");
  function show(d) {
    panel.innerHTML = "";
    if (!d) {
      html("p", "Point at a design (or click it to keep it here).", panel);
      panel.removeAttribute("data-design");
      return;
    }
    panel.setAttribute("data-design", d.design);
    html("h3", "design " + d.design + (d.pareto ? " (Pareto)" : ""), panel);
    html("p", "genome " + d.genome, panel);
    var table = html("table", undefined, panel);
    Object.keys(d.metrics).forEach(function (name) {
      var tr = html("tr", undefined, table);
      html("th", label(name), tr);
      html("td", fmt(d.metrics[name]), tr);
    });
    var source = document.querySelector('img[alt="' + d.picture + '"]');
    if (d.picture && source) {
      var img = html("img", undefined, panel);
      img.src = source.src;
      img.alt = "pictures of design " + d.design;
    } else {
      html("p", data.unpictured, panel).className = "note";
    }
  }
  function hover(d) { show(d); }
  function leave() { show(pinned); }
  function pick(d) { pinned = d; show(d); draw(); }

  function axis(svg, x0, y0, length, vertical, lo, hi, text) {
    el("line", vertical ? {x1: x0, y1: y0, x2: x0, y2: y0 - length, stroke: "#444"}
                        : {x1: x0, y1: y0, x2: x0 + length, y2: y0, stroke: "#444"}, svg);
    for (var k = 0; k <= 4; k++) {
      var v = lo + (hi - lo) * k / 4, p = length * k / 4;
      var t = el("text", vertical ? {x: x0 - 5, y: y0 - p + 3, "text-anchor": "end"}
                                  : {x: x0 + p, y: y0 + 14, "text-anchor": "middle"}, svg);
      t.setAttribute("class", "tick");
      t.textContent = fmt(v);
    }
    var caption = el("text", vertical
      ? {x: 14, y: y0 - length / 2, transform: "rotate(-90 14 " + (y0 - length / 2) + ")",
         "text-anchor": "middle"}
      : {x: x0 + length / 2, y: y0 + 32, "text-anchor": "middle"}, svg);
    caption.setAttribute("class", "axis-label");
    caption.textContent = text;
  }

  function listen(node, d) {
    node.addEventListener("mouseenter", function () { hover(d); });
    node.addEventListener("mouseleave", leave);
    node.addEventListener("click", function () { pick(d); });
  }

  var scatter = root.querySelector("svg.explorer-scatter");
  var parallel = root.querySelector("svg.explorer-parallel");
  function drawScatter(visible) {
    scatter.innerHTML = "";
    var W = 480, H = 360, L = 70, B = 50, T = 12, R = 24;
    var xn = xSelect.value, yn = ySelect.value, xs = padded(xn), ys = padded(yn);
    axis(scatter, L, H - B, W - L - R, false, xs[0], xs[1], label(xn));
    axis(scatter, L, H - B, H - B - T, true, ys[0], ys[1], label(yn));
    function px(v) { return L + (v - xs[0]) / (xs[1] - xs[0]) * (W - L - R); }
    function py(v) { return H - B - (v - ys[0]) / (ys[1] - ys[0]) * (H - B - T); }
    visible.slice().sort(function (a, b) { return a.pareto - b.pareto; }).forEach(function (d) {
      var g = el("g", {"class": "point" + (d.pareto ? " pareto" : "")
                         + (pinned === d ? " picked" : ""), "data-design": d.design}, scatter);
      var cx = px(d.metrics[xn]), cy = py(d.metrics[yn]);
      el("circle", {cx: cx, cy: cy, r: d.pareto ? 6 : 4}, g);
      // ids of points near the right edge go to their left, so that they stay inside
      var right = cx > L + 0.75 * (W - L - R);
      var t = el("text", {x: right ? cx - 7 : cx + 7, y: cy - 5,
                          "text-anchor": right ? "end" : "start"}, g);
      t.textContent = d.design;
      el("title", {}, g).textContent = "design " + d.design;
      listen(g, d);
    });
  }
  function drawParallel(visible) {
    parallel.innerHTML = "";
    var W = Math.max(360, 130 * objectives.length), H = 360, T = 20, B = 56, L = 60, R = 60;
    parallel.setAttribute("viewBox", "0 0 " + W + " " + H);
    parallel.setAttribute("width", W);
    parallel.setAttribute("height", H);
    var step = objectives.length > 1 ? (W - L - R) / (objectives.length - 1) : 0;
    objectives.forEach(function (name, k) {
      var span = extent(name), x = L + k * step;
      el("line", {x1: x, y1: T, x2: x, y2: H - B, stroke: "#444"}, parallel);
      [[span[0], H - B + 14], [span[1], T - 6]].forEach(function (pair) {
        var t = el("text", {x: x, y: pair[1], "text-anchor": "middle"}, parallel);
        t.setAttribute("class", "tick");
        t.textContent = fmt(pair[0]);
      });
      var caption = el("text", {x: x, y: H - B + 32, "text-anchor": "middle"}, parallel);
      caption.setAttribute("class", "axis-label");
      caption.textContent = label(name);
    });
    visible.slice().sort(function (a, b) { return a.pareto - b.pareto; }).forEach(function (d) {
      var points = objectives.map(function (name, k) {
        var span = extent(name);
        var y = H - B - (d.metrics[name] - span[0]) / (span[1] - span[0]) * (H - B - T);
        return (L + k * step) + "," + y;
      }).join(" ");
      var line = el("polyline", {points: points, "class": "line" + (d.pareto ? " pareto" : "")
                                 + (pinned === d ? " picked" : ""), "data-design": d.design},
                    parallel);
      el("title", {}, line).textContent = "design " + d.design;
      listen(line, d);
    });
    var note = el("text", {x: L, y: H - 6}, parallel);
    note.setAttribute("class", "tick");
    note.textContent = "each axis from the least (bottom) to the greatest value (top), "
      + "over the valid designs; lower is better";
  }
  function draw() {
    var visible = designs.filter(shown);
    count.textContent = visible.length + " of " + designs.length + " valid designs shown ("
      + visible.filter(function (d) { return d.pareto; }).length + " Pareto)";
    drawScatter(visible);
    drawParallel(visible);
  }
  draw();
  show(null);
}());
