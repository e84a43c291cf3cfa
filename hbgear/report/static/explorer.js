/* hbgear design-chart explorer (inlined into every page; loads nothing).
 *
 * window.hbgearReport holds the page's data and state for scripts and tests:
 *   kind, data, state.hover, state.selected, drawn.<panel> (what each panel drew),
 *   and the functions hover(i, j), select(i, j) (maps) or selectPoint(k) (FRC, sweep),
 *   sliceCSV(axis), panelPNG(id).
 */
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("hbgear-data").textContent);
  var R = window.hbgearReport = { kind: D.kind, data: D, state: {}, drawn: {} };
  var app = document.getElementById("app");

  var G = window.hbgearPlot;
  var el = G.el, fmt = G.fmt, finite = G.finite, range = G.range, download = G.download,
    csvText = G.csvText, PALETTE = G.PALETTE, FIXED = G.FIXED, kindColor = G.kindColor,
    viridis = G.viridis, SERIES = G.SERIES, Plot = G.Plot, canvasPanel = G.canvasPanel,
    clear = G.clear, table = G.table, drawOrbit = G.drawOrbit, drawPhase = G.drawPhase,
    drawMultipliers = G.drawMultipliers, emptyPanel = G.emptyPanel;
  R.panelPNG = function (id) { return document.getElementById(id).toDataURL("image/png"); };

  // ============================================================ map page
  function mapPage() {
    var nx = D.nx, ny = D.ny, X = D.x, Y = D.y;
    var orbitAt = {};
    D.orbits.forEach(function (o, k) { orbitAt[o.i * nx + o.j] = k; });
    var failedAt = {};
    (D.failed || []).forEach(function (f) { failedAt[f.i * nx + f.j] = f.message; });
    var labelColor = {}, c = 0;
    var count = {};
    D.label.forEach(function (k) { count[k] = (count[k] || 0) + 1; });
    D.labels.map(function (lab, k) { return [lab, count[k] || 0]; }).sort(function (a, b) { return b[1] - a[1]; })
      .forEach(function (e) { labelColor[e[0]] = FIXED.hasOwnProperty(e[0]) ? FIXED[e[0]] : PALETTE[c++ % PALETTE.length]; });
    function edges(g) {
      var e = new Array(g.length + 1);
      if (g.length === 1) return [g[0] - 0.5, g[0] + 0.5];
      for (var k = 1; k < g.length; k++) e[k] = 0.5 * (g[k - 1] + g[k]);
      e[0] = g[0] - (e[1] - g[0]); e[g.length] = g[g.length - 1] + (g[g.length - 1] - e[g.length - 1]);
      return e;
    }
    var XE = edges(X), YE = edges(Y);
    var FIELDS = [["label", "label map (I/P)"], ["nmdc", "NMDC"], ["bmdc", "BMDC"], ["dlc", "DLC"]];
    if (D.method === "harmonic_balance") FIELDS[0][1] = "label map (n/I)";
    var maps = el("div", { "class": "group maps" }, app);
    var side = el("div", { "class": "column" }, app);
    var ro = el("section", { "class": "panel", id: "readout-panel" }, side);
    el("h2", { text: "cell under the pointer" }, ro);
    var readout = el("div", { id: "readout" }, ro);
    el("p", { "class": "hint", text: "hover a map for a cell's values; click to select it; the arrow keys move the selection" }, ro);
    var notes = el("div", { id: "notes" }, side);
    (D.notes || []).forEach(function (t) { el("p", { "class": "note", text: t }, notes); });
    var sel = el("section", { "class": "panel", id: "selection-panel" }, side);
    el("h2", { text: "selected cell" }, sel);
    var selTable = el("div", { id: "selection" }, sel);
    var orbitNote = el("p", { "class": "note", id: "orbit-note" }, sel);
    var opts = el("p", { "class": "hint", id: "map-options" }, ro);
    [["points", "bifurcation points"], ["cells", "precomputed cells"]].forEach(function (o) {
      var lab = el("label", {}, opts), box = el("input", { type: "checkbox", id: "show-" + o[0] }, lab);
      box.checked = true; R.state["show_" + o[0]] = true;
      lab.appendChild(document.createTextNode(" " + o[1] + "  "));
      box.addEventListener("change", function () { R.state["show_" + o[0]] = box.checked; drawMaps(); });
    });
    var grid = el("div", { "class": "group wide", id: "cell-panels" }, app);
    var slices = el("div", { "class": "group wide", id: "slice-panels" }, app);
    var panels = {};
    var W = 420, H = 320;
    FIELDS.forEach(function (f) { panels[f[0]] = canvasPanel(maps, "map-" + f[0], f[1], W, H); });
    var orbitPn = canvasPanel(grid, "orbit", "orbit", 540, 280);
    var phasePn = canvasPanel(grid, "phase", "phase portrait", 340, 280);
    var muPn = canvasPanel(grid, "multipliers", "Floquet multipliers", 300, 280);
    var sliceX = canvasPanel(slices, "slice-x", "slice along " + D.x_name, 560, 360,
      [["CSV", function () { download("slice_" + D.x_name + ".csv", "data:text/csv;charset=utf-8," + encodeURIComponent(R.sliceCSV("x"))); }, "download the slice as CSV"]]);
    var sliceY = canvasPanel(slices, "slice-y", "slice along " + D.y_name, 560, 360,
      [["CSV", function () { download("slice_" + D.y_name + ".csv", "data:text/csv;charset=utf-8," + encodeURIComponent(R.sliceCSV("y"))); }, "download the slice as CSV"]]);
    var plots = {};
    var BOX = [62, 12, W - 62 - 96, H - 58];
    function cellValue(f, k) { return f === "label" ? D.labels[D.label[k]] : D[f][k]; }
    // the cells of a map are drawn once into an off-screen canvas, then copied at every redraw
    var images = {};
    function uniform(g) {
      if (g.length < 3) return true;
      var h = (g[g.length - 1] - g[0]) / (g.length - 1);
      for (var k = 1; k < g.length; k++) if (Math.abs(g[k] - g[k - 1] - h) > 1e-6 * Math.abs(h)) return false;
      return true;
    }
    function rgb(color) {
      if (color.charAt(0) === "#") return [1, 3, 5].map(function (k) { return parseInt(color.substr(k, 2), 16); });
      return color.replace(/[^0-9,]/g, "").split(",").map(Number);
    }
    function cellColor(f, k, vr) {
      var v = cellValue(f, k);
      if (f === "label") return labelColor[v];
      return finite(v) ? viridis((v - vr[0]) / (vr[1] - vr[0])) : "#ececec";
    }
    function cellImage(f, p, vr) {
      if (images[f]) return images[f];
      var off = document.createElement("canvas"), pn = panels[f];
      off.width = pn.canvas.width; off.height = pn.canvas.height;
      var c = off.getContext("2d"), i, j, k;
      if (uniform(X) && uniform(Y)) {          // one pixel per cell, scaled without smoothing
        var img = document.createElement("canvas"), memo = {};
        img.width = nx; img.height = ny;
        var ic = img.getContext("2d"), data = ic.createImageData(nx, ny);
        for (i = 0; i < ny; i++) for (j = 0; j < nx; j++) {
          k = i * nx + j;
          var col = cellColor(f, k, vr), q = memo[col] || (memo[col] = rgb(col)), o = 4 * ((ny - 1 - i) * nx + j);
          data.data[o] = q[0]; data.data[o + 1] = q[1]; data.data[o + 2] = q[2]; data.data[o + 3] = 255;
        }
        ic.putImageData(data, 0, 0);
        c.imageSmoothingEnabled = false;
        c.drawImage(img, p.px(XE[0]), p.py(YE[ny]), p.px(XE[nx]) - p.px(XE[0]), p.py(YE[0]) - p.py(YE[ny]));
      } else {
        for (i = 0; i < ny; i++) {
          var y0 = p.py(YE[i + 1]), y1 = p.py(YE[i]);
          for (j = 0; j < nx; j++) {
            c.fillStyle = cellColor(f, i * nx + j, vr);
            var x0 = p.px(XE[j]), x1 = p.px(XE[j + 1]);
            c.fillRect(Math.floor(x0), Math.floor(y0), Math.ceil(x1) - Math.floor(x0), Math.ceil(y1) - Math.floor(y0));
          }
        }
      }
      return (images[f] = off);
    }
    function drawMap(f) {
      var pn = panels[f]; clear(pn);
      var p = plots[f] = new Plot(pn.ctx, BOX, [XE[0], XE[nx]], [YE[0], YE[ny]], { xlabel: D.x_name, ylabel: D.y_name });
      var vr = f === "label" ? null : range([D[f]], 0);
      var ctx = pn.ctx;
      ctx.drawImage(cellImage(f, p, vr), 0, 0);
      p.clip();
      (D.curves || []).forEach(function (cv) { p.line(cv.x, cv.y, { color: kindColor(cv.kind), width: 2 }); });
      var kinds = {};
      D.special.forEach(function (s) {
        kinds[s.kind] = true;
        if (R.state.show_points) p.dot(s.x, s.y, 2.2, kindColor(s.kind), "#fff");
      });
      if (f === "label" && R.state.show_cells) D.orbits.forEach(function (o) {
        ctx.fillStyle = "rgba(255,255,255,0.9)"; ctx.strokeStyle = "#000"; ctx.lineWidth = 0.6;
        ctx.beginPath(); ctx.arc(p.px(X[o.j]), p.py(Y[o.i]), 1.8, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
      });
      var s = R.state.selected;
      if (s) {
        ctx.strokeStyle = "#000"; ctx.lineWidth = 2;
        var sx0 = p.px(XE[s.j]), sx1 = p.px(XE[s.j + 1]), sy0 = p.py(YE[s.i + 1]), sy1 = p.py(YE[s.i]);
        ctx.strokeRect(sx0 - 2, sy0 - 2, Math.max(sx1 - sx0, 2) + 4, Math.max(sy1 - sy0, 2) + 4);
      }
      p.unclip(); p.axes();
      var lx = BOX[0] + BOX[2] + 10, items = [];
      if (f === "label") {
        // most frequent first, with its cell count; the rarest give way when the box is full
        D.labels.forEach(function (lab, k) {
          items.push({ color: labelColor[lab], text: (lab || "(none)") + " (" + D.label_counts[k] + ")", box: true });
        });
        var room = Math.floor((BOX[3] - 60) / 14);
        if (items.length > room) {
          var rest = items.length - room + 1;
          items = items.slice(0, room - 1).concat([{ color: "#fff", text: "+" + rest + " rarer labels", box: true }]);
        }
      } else if (!D[f].some(finite)) {
        ctx.fillStyle = "#555"; ctx.font = "12px sans-serif"; ctx.textAlign = "center"; ctx.textBaseline = "middle";
        ctx.fillText("no " + f.toUpperCase() + " in this map", BOX[0] + BOX[2] / 2, BOX[1] + BOX[3] / 2);
      } else {
        var cb = [lx, BOX[1] + 4, 14, Math.min(150, BOX[3] - 90)];
        for (var q = 0; q < cb[3]; q++) { ctx.fillStyle = viridis(1 - q / cb[3]); ctx.fillRect(cb[0], cb[1] + q, cb[2], 1); }
        ctx.strokeStyle = "#777"; ctx.strokeRect(cb[0], cb[1], cb[2], cb[3]);
        ctx.fillStyle = "#222"; ctx.font = "11px sans-serif"; ctx.textAlign = "left"; ctx.textBaseline = "middle";
        var dr = range([D[f]], -0.0);
        if (dr[1] - dr[0] < 1e-8) ctx.fillText(fmt(0.5 * (dr[0] + dr[1]), 3) + " (constant)", cb[0] + 18, cb[1] + cb[3] / 2);
        else { ctx.fillText(fmt(vr[1], 3), cb[0] + 18, cb[1] + 4); ctx.fillText(fmt(vr[0], 3), cb[0] + 18, cb[1] + cb[3] - 4); }
      }
      var top = f === "label" ? BOX[1] + 2 : BOX[1] + Math.min(150, BOX[3] - 90) + 26;
      Object.keys(kinds).sort().forEach(function (kd) { items.push({ color: kindColor(kd), text: kd, box: true }); });
      (D.curves || []).forEach(function (cv) { if (!kinds[cv.kind]) { kinds[cv.kind] = 1; items.push({ color: kindColor(cv.kind), text: cv.kind + " curve" }); } });
      p.legend(items, [lx, top]);
      R.drawn["map-" + f] = { cells: nx * ny, curves: (D.curves || []).length, special: D.special.length,
        legend: items.map(function (it) { return it.text; }) };
    }
    function drawMaps() { FIELDS.forEach(function (f) { drawMap(f[0]); }); }
    function cellAt(f, ev) {
      var p = plots[f], r = panels[f].canvas.getBoundingClientRect();
      var mx = (ev.clientX - r.left) * panels[f].canvas.width / r.width, my = (ev.clientY - r.top) * panels[f].canvas.height / r.height;
      if (mx < BOX[0] || mx > BOX[0] + BOX[2] || my < BOX[1] || my > BOX[1] + BOX[3]) return null;
      var xv = p.ix(mx), yv = p.iy(my), i = 0, j = 0;
      while (j < nx - 1 && XE[j + 1] < xv) j++;
      while (i < ny - 1 && YE[i + 1] < yv) i++;
      return { i: i, j: j };
    }
    function values(i, j) {
      var k = i * nx + j, o = orbitAt.hasOwnProperty(k) ? D.orbits[orbitAt[k]] : null;
      var v = { i: i, j: j, label: D.labels[D.label[k]], period: D.period[k], impact: D.impact[k], n: D.n[k],
        nmdc: D.nmdc[k], bmdc: D.bmdc[k], dlc: D.dlc[k], lam_min: D.lam_min[k], lam_max: D.lam_max[k],
        max_mu: o ? o.max_mu : null, precomputed: !!o };
      v[D.x_name] = X[j]; v[D.y_name] = Y[i];
      return v;
    }
    function rows(v) {
      var out = [[D.x_name, fmt(v[D.x_name], 8), "x"], [D.y_name, fmt(v[D.y_name], 8), "y"],
        ["label", v.label, "label"], ["period P", String(v.period), "period"],
        ["impact state I", v.impact < 0 ? "\u2014" : String(v.impact), "impact"]];
      if (D.method === "harmonic_balance") out.push(["stable solutions n", String(v.n), "n"]);
      out.push(["NMDC", fmt(v.nmdc), "nmdc"], ["BMDC", fmt(v.bmdc), "bmdc"], ["DLC", fmt(v.dlc), "dlc"],
        ["max |\u03bc|", v.max_mu === null ? "\u2014 (not precomputed)" : fmt(v.max_mu), "max_mu"],
        ["orbit in the page", v.precomputed ? "yes" : "no (a click shows the nearest)", "precomputed"],
        ["\u03bb min", fmt(v.lam_min), "lam_min"], ["\u03bb max", fmt(v.lam_max), "lam_max"]);
      return out;
    }
    R.hover = function (i, j) {
      var v = values(i, j); R.state.hover = v;
      table(readout, rows(v)); readout.setAttribute("data-i", i); readout.setAttribute("data-j", j);
      return v;
    };
    function nearestOrbit(i, j) {
      var best = -1, bd = Infinity;
      D.orbits.forEach(function (o, k) {
        var d = Math.pow((o.i - i) / Math.max(ny - 1, 1), 2) + Math.pow((o.j - j) / Math.max(nx - 1, 1), 2);
        if (d < bd) { bd = d; best = k; }
      });
      return best;
    }
    R.select = function (i, j) {
      var k = i * nx + j, v = values(i, j), oi = orbitAt.hasOwnProperty(k) ? orbitAt[k] : nearestOrbit(i, j);
      R.state.selected = { i: i, j: j, orbit: oi, nearest: !orbitAt.hasOwnProperty(k) };
      table(selTable, rows(v));
      drawMaps();
      var note = "";
      if (oi < 0) {
        note = "No orbit is stored in this page.";
        [orbitPn, phasePn, muPn].forEach(function (pn) { emptyPanel(pn, "no orbit stored"); });
        R.drawn.orbit = R.drawn.phase = R.drawn.multipliers = null;
      } else {
        var o = D.orbits[oi], where = D.x_name + " = " + fmt(X[o.j]) + ", " + D.y_name + " = " + fmt(Y[o.i]);
        if (R.state.selected.nearest) {
          note = "This cell (" + v.label + ") is not precomputed" + (failedAt[k] ? " (" + failedAt[k] + ")" : "") +
            ": showing the nearest precomputed orbit, at " + where + " (" + o.label + ").";
        } else if (D.method === "shooting" && o.label !== v.label) {
          note = "The orbit solved again is " + o.label + "; the map's cell is " + v.label + ".";
        }
        var head = "orbit " + o.label + " at " + where + ", P = " + o.period;
        R.drawn.orbit = drawOrbit(orbitPn, o.lam, o.samples, o.period, D.b, head);
        R.drawn.orbit.i = o.i; R.drawn.orbit.j = o.j;
        R.drawn.phase = drawPhase(phasePn, o.lam, o.dlam, o.samples, o.period, D.b, "phase portrait (\u03bb, \u03bb\u2032)");
        R.drawn.multipliers = drawMultipliers(muPn, o.mu, "Floquet multipliers");
        if (o.reasons && o.reasons.length) orbitPn.titleEl.textContent += " \u2014 precomputed: " + o.reasons.join(", ");
      }
      orbitNote.textContent = note;
      drawSlices();
      return R.state.selected;
    };
    function sliceRows(axis) {
      var s = R.state.selected, out = [];
      if (!s) return out;
      var count = axis === "x" ? nx : ny;
      for (var m = 0; m < count; m++) {
        var i = axis === "x" ? s.i : m, j = axis === "x" ? m : s.j, v = values(i, j);
        out.push(v);
      }
      return out;
    }
    R.sliceCSV = function (axis) {
      var name = axis === "x" ? D.x_name : D.y_name, other = axis === "x" ? D.y_name : D.x_name;
      var rs = sliceRows(axis);
      return csvText([name, other, "label", "period", "impact_state", "nmdc", "bmdc", "dlc", "lam_min", "lam_max", "max_abs_multiplier"],
        rs.map(function (v) { return [v[name], v[other], v.label, v.period, v.impact, v.nmdc, v.bmdc, v.dlc, v.lam_min, v.lam_max, v.max_mu]; }));
    };
    function drawSlice(pn, axis) {
      clear(pn);
      var rs = sliceRows(axis), name = axis === "x" ? D.x_name : D.y_name, s = R.state.selected;
      var g = axis === "x" ? X : Y, at = axis === "x" ? X[s.j] : Y[s.i];
      var w = pn.canvas.width, h = pn.canvas.height, top = [62, 12, w - 150, (h - 80) * 0.55], bot = [62, 22 + top[3] + 12, w - 150, (h - 80) * 0.45 - 10];
      var xr = [axis === "x" ? XE[0] : YE[0], axis === "x" ? XE[nx] : YE[ny]];
      var series = [["nmdc", "NMDC", SERIES[0]], ["bmdc", "BMDC", SERIES[1]], ["dlc", "DLC", SERIES[2]]];
      var p1 = new Plot(pn.ctx, top, xr, range(series.map(function (q) { return rs.map(function (v) { return v[q[0]]; }); })), { ylabel: "duty, load" });
      // the labels along the slice, as a strip over the top plot
      rs.forEach(function (v, m) {
        var e = axis === "x" ? XE : YE, x0 = p1.px(e[m]), x1 = p1.px(e[m + 1]);
        pn.ctx.fillStyle = labelColor[v.label]; pn.ctx.fillRect(x0, 2, x1 - x0 + 0.5, 8);
      });
      p1.clip();
      series.forEach(function (q) { p1.line(g, rs.map(function (v) { return v[q[0]]; }), { color: q[2], width: 1.6 }); });
      p1.vline(at, { color: "#000", width: 1, dash: [4, 3] });
      p1.unclip(); p1.axes();
      p1.legend(series.map(function (q) { return { color: q[2], text: q[1] }; }), [top[0] + top[2] + 10, top[1] + 4]);
      var lams = [rs.map(function (v) { return v.lam_min; }), rs.map(function (v) { return v.lam_max; })];
      var p2 = new Plot(pn.ctx, bot, xr, range(lams.concat(D.b !== null ? [[D.b, -D.b]] : [])), { xlabel: name, ylabel: "\u03bb extremes" });
      p2.clip();
      if (D.b !== null) { p2.hline(D.b, { color: "#777", width: 1, dash: [6, 4] }); p2.hline(-D.b, { color: "#777", width: 1, dash: [6, 4] }); }
      p2.line(g, lams[0], { color: SERIES[3], width: 1.6 }); p2.line(g, lams[1], { color: SERIES[4], width: 1.6 });
      p2.vline(at, { color: "#000", width: 1, dash: [4, 3] });
      p2.unclip(); p2.axes();
      p2.legend([{ color: SERIES[3], text: "\u03bb min" }, { color: SERIES[4], text: "\u03bb max" }, { color: "#777", text: "\u00b1b" }], [bot[0] + bot[2] + 10, bot[1] + 4]);
      var other = axis === "x" ? D.y_name + " = " + fmt(Y[s.i]) : D.x_name + " = " + fmt(X[s.j]);
      pn.titleEl.textContent = "slice along " + name + " at " + other;
      R.drawn["slice-" + axis] = { cells: rs.length, at: axis === "x" ? Y[s.i] : X[s.j] };
    }
    function drawSlices() { drawSlice(sliceX, "x"); drawSlice(sliceY, "y"); }
    FIELDS.forEach(function (f) {
      var cv = panels[f[0]].canvas;
      cv.addEventListener("mousemove", function (ev) { var c = cellAt(f[0], ev); if (c) R.hover(c.i, c.j); });
      cv.addEventListener("click", function (ev) { var c = cellAt(f[0], ev); if (c) R.select(c.i, c.j); });
    });
    // the arrow keys move the selection by one cell
    var STEP = { ArrowLeft: [0, -1], ArrowRight: [0, 1], ArrowUp: [1, 0], ArrowDown: [-1, 0] };
    document.addEventListener("keydown", function (ev) {
      var s = R.state.selected, d = STEP[ev.key];
      if (!s || !d) return;
      ev.preventDefault();
      var i = Math.min(ny - 1, Math.max(0, s.i + d[0])), j = Math.min(nx - 1, Math.max(0, s.j + d[1]));
      R.select(i, j); R.hover(i, j);
    });
    R.cellCenter = function (f, i, j) {
      var p = plots[f], r = panels[f].canvas.getBoundingClientRect();
      return { x: p.px(X[j]) * r.width / panels[f].canvas.width, y: p.py(Y[i]) * r.height / panels[f].canvas.height,
        width: r.width, height: r.height };
    };
    document.getElementById("subtitle").textContent = (D.system ? D.system + " \u2014 " : "") + D.method + " map of " +
      D.x_name + " \u00d7 " + D.y_name + ", " + nx + " \u00d7 " + ny + " cells, " + D.orbits.length +
      " precomputed orbits (white dots on the label map); hbgear " + D.version;
    drawMaps();
    var first = D.orbits.length ? D.orbits[0] : { i: Math.floor(ny / 2), j: Math.floor(nx / 2) };
    R.hover(first.i, first.j);
    R.select(first.i, first.j);
  }

  // ============================================================ FRC page
  function frcPage() {
    var m = D.omega.length, n = D.dof_names.length, H = D.harmonics, nu = D.subharmonic, L = D.lam_dof;
    var row = el("div", { "class": "group" }, app);
    var side = el("div", { "class": "column" }, app);
    var ro = el("section", { "class": "panel", id: "readout-panel" }, side);
    el("h2", { text: "point under the pointer" }, ro);
    var readout = el("div", { id: "readout" }, ro);
    el("p", { "class": "hint", text: "hover a curve for a point's values; click to rebuild its time history" }, ro);
    var dofs = el("p", { "class": "hint", id: "dof-options" }, ro), shown = D.dof_names.map(function () { return true; });
    dofs.appendChild(document.createTextNode("amplitudes: "));
    D.dof_names.forEach(function (nm, d) {
      var lab = el("label", {}, dofs), box = el("input", { type: "checkbox", id: "show-dof-" + d }, lab);
      box.checked = true; lab.appendChild(document.createTextNode(" " + nm + "  "));
      box.addEventListener("change", function () { shown[d] = box.checked; draw(); });
    });
    R.state.shown = shown;
    if (D.message) el("p", { "class": "note", text: "the curve: " + D.message }, side);
    var grid = el("div", { "class": "group wide" }, app);
    var ampPn = canvasPanel(row, "amplitude", "amplitude of every DOF at \u03a9", 590, 360,
      [["CSV", function () { download("frc.csv", "data:text/csv;charset=utf-8," + encodeURIComponent(R.curveCSV())); }, "download the curve as CSV"]]);
    var lamPn = canvasPanel(row, "lam-extremes", "extremes of \u03bb", 590, 360);
    var histPn = canvasPanel(grid, "orbit", "time history", 560, 280);
    var phasePn = canvasPanel(grid, "phase", "phase portrait", 360, 280);
    var muPn = canvasPanel(grid, "multipliers", "Floquet multipliers", 320, 280);
    var plots = {};
    // segments: consecutive points of one branch, solid where both ends are stable
    function drawCurves(p, ys, color) {
      for (var k = 0; k + 1 < m; k++) {
        if (D.branch[k] !== D.branch[k + 1]) continue;
        var st = D.stable[k] && D.stable[k + 1];
        p.line([D.omega[k], D.omega[k + 1]], [ys[k], ys[k + 1]], { color: color, width: st ? 1.8 : 1.3, dash: st ? [] : [5, 4] });
      }
    }
    function marks(p, ys, names) {
      D.special.forEach(function (s) {
        var k = s.index;
        if (k < 0 || k >= m) return;
        p.dot(s.omega, ys[k], 4, kindColor(s.kind), "#fff");
        if (names && finite(ys[k])) {
          p.ctx.fillStyle = kindColor(s.kind); p.ctx.font = "10px sans-serif"; p.ctx.textAlign = "left";
          p.ctx.textBaseline = "bottom"; p.ctx.fillText(s.kind, p.px(s.omega) + 5, p.py(ys[k]) - 3);
        }
      });
    }
    function kindsLegend() {
      var ks = {}; D.special.forEach(function (s) { ks[s.kind] = 1; });
      return Object.keys(ks).sort().map(function (k) { return { color: kindColor(k), text: k, box: true }; });
    }
    var BOX = [62, 12, 590 - 62 - 125, 360 - 58];
    function draw() {
      var sel = R.state.selected;
      clear(ampPn);
      var p = plots.amplitude = new Plot(ampPn.ctx, BOX, range([D.omega], 0.02), range(D.amplitude, 0.05), { xlabel: "\u03a9", ylabel: "amplitude" });
      p.clip();
      for (var d = 0; d < n; d++) if (shown[d]) drawCurves(p, D.amplitude[d], SERIES[d % SERIES.length]);
      for (d = 0; d < n; d++) if (shown[d]) marks(p, D.amplitude[d]);
      if (sel) p.vline(D.omega[sel.k], { color: "#000", width: 1, dash: [3, 3] });
      p.unclip(); p.axes();
      var items = D.dof_names.map(function (nm, d) { return { color: SERIES[d % SERIES.length], text: nm }; })
        .filter(function (it, d) { return shown[d]; });
      p.legend(items.concat([{ color: "#444", text: "solid: stable" }, { color: "#bbb", text: "dashed: unstable" }]).concat(kindsLegend()), [BOX[0] + BOX[2] + 10, BOX[1] + 2]);
      clear(lamPn);
      var q = plots.lam = new Plot(lamPn.ctx, BOX, range([D.omega], 0.02), range([D.lam_min, D.lam_max, D.b !== null ? [D.b, -D.b] : []], 0.05), { xlabel: "\u03a9", ylabel: "\u03bb" });
      q.clip();
      if (D.b !== null) { q.hline(D.b, { color: "#777", width: 1, dash: [6, 4] }); q.hline(-D.b, { color: "#777", width: 1, dash: [6, 4] }); }
      drawCurves(q, D.lam_max, SERIES[4]); drawCurves(q, D.lam_min, SERIES[3]);
      marks(q, D.lam_max, true); marks(q, D.lam_min, true);
      if (sel) { q.dot(D.omega[sel.k], D.lam_max[sel.k], 5, "#000"); q.dot(D.omega[sel.k], D.lam_min[sel.k], 5, "#000"); }
      q.unclip(); q.axes();
      q.legend([{ color: SERIES[4], text: "\u03bb max" }, { color: SERIES[3], text: "\u03bb min" }, { color: "#777", text: "\u00b1b" }].concat(kindsLegend()), [BOX[0] + BOX[2] + 10, BOX[1] + 2]);
      R.drawn.curves = { points: m, dofs: shown.filter(Boolean).length, special: D.special.length };
    }
    function maxMu(k) {
      var a = 0, ok = false;
      (D.mu[k] || []).forEach(function (z) { if (z) { ok = true; a = Math.max(a, Math.hypot(z[0], z[1])); } });
      return ok ? a : null;
    }
    function values(k) {
      return { k: k, omega: D.omega[k], branch: D.branch[k], stable: D.stable[k], impact: D.impact[k],
        lam_min: D.lam_min[k], lam_max: D.lam_max[k], max_mu: maxMu(k), amplitude: D.amplitude[L][k] };
    }
    function rows(v) {
      var sp = D.special.filter(function (s) { return s.index === v.k; }).map(function (s) { return s.kind; });
      return [["\u03a9", fmt(v.omega, 8), "omega"], ["point", v.k + " (branch " + v.branch + ")", "index"],
        ["stable", v.stable ? "yes" : "no", "stable"], ["impact state I", String(v.impact), "impact"],
        ["amplitude of " + D.dof_names[L], fmt(v.amplitude), "amplitude"],
        ["\u03bb min", fmt(v.lam_min), "lam_min"], ["\u03bb max", fmt(v.lam_max), "lam_max"],
        ["max |\u03bc|", fmt(v.max_mu), "max_mu"], ["special point", sp.length ? sp.join(", ") : "\u2014", "special"]];
    }
    R.hoverPoint = function (k) { var v = values(k); R.state.hover = v; table(readout, rows(v)); readout.setAttribute("data-k", k); return v; };
    // q_d(tau) from the harmonics: theta = (Omega / nu) tau over one period nu T
    R.history = function (k, perPeriod) {
      var X = D.X[k], w = D.omega[k] / nu, N = perPeriod * nu, q = [], dq = [];
      for (var s = 0; s <= N; s++) {
        var th = 2 * Math.PI * s / N, a = X[L], da = 0;
        for (var h = 1; h <= H; h++) {
          var c = X[(2 * h - 1) * n + L], sn = X[(2 * h) * n + L];
          a += c * Math.cos(h * th) + sn * Math.sin(h * th);
          da += w * h * (-c * Math.sin(h * th) + sn * Math.cos(h * th));
        }
        q.push(a); dq.push(da);
      }
      return { lam: q, dlam: dq };
    };
    R.selectPoint = function (k) {
      R.state.selected = { k: k };
      var per = 256, hst = R.history(k, per);
      var head = "time history at \u03a9 = " + fmt(D.omega[k]) + " (" + (D.stable[k] ? "stable" : "unstable") + "), rebuilt from " + H + " harmonics";
      R.drawn.orbit = drawOrbit(histPn, hst.lam, per, nu, D.b, head);
      R.drawn.orbit.k = k;
      R.drawn.phase = drawPhase(phasePn, hst.lam, hst.dlam, per, nu, D.b, "phase portrait (\u03bb, \u03bb\u2032)");
      if (D.mu[k] && D.mu[k].some(function (z) { return z; })) R.drawn.multipliers = drawMultipliers(muPn, D.mu[k], "Floquet multipliers");
      else { emptyPanel(muPn, "no multipliers stored"); R.drawn.multipliers = { count: 0 }; }
      draw();
      return R.state.selected;
    };
    R.curveCSV = function () {
      var head = ["omega", "branch", "stable", "impact_state", "lam_min", "lam_max", "max_abs_multiplier"].concat(D.dof_names.map(function (d) { return "amp_" + d; }));
      var rs = [];
      for (var k = 0; k < m; k++) rs.push([D.omega[k], D.branch[k], D.stable[k] ? 1 : 0, D.impact[k], D.lam_min[k], D.lam_max[k], maxMu(k)].concat(D.amplitude.map(function (a) { return a[k]; })));
      return csvText(head, rs);
    };
    R.sliceCSV = R.curveCSV;
    function nearest(pn, plot, ev, ysets) {
      var r = pn.canvas.getBoundingClientRect();
      var mx = (ev.clientX - r.left) * pn.canvas.width / r.width, my = (ev.clientY - r.top) * pn.canvas.height / r.height;
      var best = -1, bd = Infinity;
      for (var k = 0; k < m; k++) ysets.forEach(function (ys) {
        var d = Math.pow(plot.px(D.omega[k]) - mx, 2) + Math.pow(plot.py(ys[k]) - my, 2);
        if (d < bd) { bd = d; best = k; }
      });
      return best;
    }
    R.pointCenter = function (panel, k, series) {
      var pn = panel === "lam" ? lamPn : ampPn, p = plots[panel], r = pn.canvas.getBoundingClientRect();
      var ys = panel === "lam" ? (series === "min" ? D.lam_min : D.lam_max) : D.amplitude[series || 0];
      return { x: p.px(D.omega[k]) * r.width / pn.canvas.width, y: p.py(ys[k]) * r.height / pn.canvas.height, width: r.width, height: r.height };
    };
    function curvesOf(panel) {
      return panel === "lam" ? [D.lam_min, D.lam_max] : D.amplitude.filter(function (a, d) { return shown[d]; });
    }
    [[ampPn, "amplitude"], [lamPn, "lam"]].forEach(function (a) {
      a[0].canvas.addEventListener("mousemove", function (ev) { var k = nearest(a[0], plots[a[1]], ev, curvesOf(a[1])); if (k >= 0) R.hoverPoint(k); });
      a[0].canvas.addEventListener("click", function (ev) { var k = nearest(a[0], plots[a[1]], ev, curvesOf(a[1])); if (k >= 0) R.selectPoint(k); });
    });
    document.getElementById("subtitle").textContent = (D.system ? D.system + " \u2014 " : "") + D.method.toUpperCase() +
      " frequency response, H = " + H + (nu > 1 ? ", \u03bd = " + nu : "") + ", " + m + " points; hbgear " + D.version;
    draw();
    if (m) { R.hoverPoint(0); R.selectPoint(0); }
  }

  // ============================================================ sweep page
  function sweepPage() {
    var P = D.points, m = P.length;
    var row = el("div", { "class": "group" }, app);
    var side = el("div", { "class": "column" }, app);
    var ro = el("section", { "class": "panel", id: "readout-panel" }, side);
    el("h2", { text: "point under the pointer" }, ro);
    var readout = el("div", { id: "readout" }, ro);
    var csv = function () { download("sweep.csv", "data:text/csv;charset=utf-8," + encodeURIComponent(R.sliceCSV())); };
    var bif = canvasPanel(row, "bifurcation", "bifurcation diagram: \u03bb at \u03c4 = kT", 590, 360, [["CSV", csv, "download the sweep as CSV"]]);
    var met = canvasPanel(row, "metrics", "NMDC, BMDC, DLC", 590, 360);
    var om = P.map(function (p) { return p.omega; });
    var BOX = [62, 12, 590 - 62 - 130, 360 - 58], plots = {};
    var DIRC = { up: SERIES[0], down: SERIES[1] };
    function draw() {
      clear(bif);
      var all = []; P.forEach(function (p) { all = all.concat(p.poincare); });
      var p = plots.bif = new Plot(bif.ctx, BOX, range([om], 0.02), range([all, P.map(function (q) { return q.lam_min; }), P.map(function (q) { return q.lam_max; })]), { xlabel: "\u03a9", ylabel: "\u03bb" });
      p.clip();
      P.forEach(function (q) { q.poincare.forEach(function (v) { p.dot(q.omega, v, 1.6, DIRC[q.direction] || "#000"); }); });
      ["up", "down"].forEach(function (d) {
        var sel = P.filter(function (q) { return q.direction === d; });
        p.line(sel.map(function (q) { return q.omega; }), sel.map(function (q) { return q.lam_min; }), { color: DIRC[d], width: 0.8, dash: [2, 3] });
        p.line(sel.map(function (q) { return q.omega; }), sel.map(function (q) { return q.lam_max; }), { color: DIRC[d], width: 0.8, dash: [2, 3] });
      });
      var s = R.state.selected; if (s) p.vline(P[s.k].omega, { color: "#000", width: 1, dash: [3, 3] });
      p.unclip(); p.axes();
      var dirs = ["up", "down"].filter(function (d) { return P.some(function (q) { return q.direction === d; }); });
      p.legend(dirs.map(function (d) { return { color: DIRC[d], text: "sweep " + d, box: true }; }).concat([{ color: "#888", text: "\u03bb extremes" }]), [BOX[0] + BOX[2] + 10, BOX[1] + 2]);
      clear(met);
      var keys = [["nmdc", "NMDC"], ["bmdc", "BMDC"], ["dlc", "DLC"]];
      var q2 = plots.met = new Plot(met.ctx, BOX, range([om], 0.02), range(keys.map(function (k) { return P.map(function (q) { return q[k[0]]; }); })), { xlabel: "\u03a9", ylabel: "duty, load" });
      q2.clip();
      keys.forEach(function (k, c) {
        P.forEach(function (q) { q2.dot(q.omega, q[k[0]], q.direction === "down" ? 1.4 : 2, SERIES[c]); });
      });
      if (s) q2.vline(P[s.k].omega, { color: "#000", width: 1, dash: [3, 3] });
      q2.unclip(); q2.axes();
      q2.legend(keys.map(function (k, c) { return { color: SERIES[c], text: k[1], box: true }; }), [BOX[0] + BOX[2] + 10, BOX[1] + 2]);
      R.drawn.bifurcation = { points: m, poincare: all.length };
    }
    function rows(q, k) {
      return [["\u03a9", fmt(q.omega, 8), "omega"], ["point", k + " (sweep " + q.direction + ")", "index"], ["label", String(q.label), "label"],
        ["period P", String(q.period), "period"], ["NMDC", fmt(q.nmdc), "nmdc"], ["BMDC", fmt(q.bmdc), "bmdc"], ["DLC", fmt(q.dlc), "dlc"],
        ["\u03bb min", fmt(q.lam_min), "lam_min"], ["\u03bb max", fmt(q.lam_max), "lam_max"]];
    }
    R.hoverPoint = function (k) { R.state.hover = P[k]; table(readout, rows(P[k], k)); readout.setAttribute("data-k", k); return P[k]; };
    R.selectPoint = function (k) { R.state.selected = { k: k }; R.hoverPoint(k); draw(); return R.state.selected; };
    R.sliceCSV = function () {
      return csvText(["omega", "direction", "label", "period", "nmdc", "bmdc", "dlc", "lam_min", "lam_max"],
        P.map(function (q) { return [q.omega, q.direction, q.label, q.period, q.nmdc, q.bmdc, q.dlc, q.lam_min, q.lam_max]; }));
    };
    [[bif, "bif"], [met, "met"]].forEach(function (a) {
      function pick(ev) {
        var r = a[0].canvas.getBoundingClientRect(), mx = (ev.clientX - r.left) * a[0].canvas.width / r.width, w = plots[a[1]].ix(mx), best = -1, bd = Infinity;
        P.forEach(function (q, k) { var d = Math.abs(q.omega - w); if (d < bd) { bd = d; best = k; } });
        return best;
      }
      a[0].canvas.addEventListener("mousemove", function (ev) { var k = pick(ev); if (k >= 0) R.hoverPoint(k); });
      a[0].canvas.addEventListener("click", function (ev) { var k = pick(ev); if (k >= 0) R.selectPoint(k); });
    });
    document.getElementById("subtitle").textContent = "brute-force sweep" + (D.preset ? " of " + D.preset : "") + " " + (D.set || []).join(" ") + ", " + m + " points; hbgear " + D.version;
    draw();
    if (m) R.selectPoint(0);
  }

  ({ map: mapPage, frc: frcPage, sweep: sweepPage })[D.kind]();
  R.ready = true;
})();
