/* hbgear design-chart explorer: the drawing helpers (inlined into every page before
 * explorer.js; loads nothing).  Plain canvas 2-D drawing: axes with ticks, lines, dots,
 * legends, the panels with their PNG export, and the three orbit panels that the map and
 * FRC pages share (lam(tau) with the contact intervals, the phase portrait with the
 * Poincare points, the Floquet multipliers against the unit circle).
 */
window.hbgearPlot = (function () {
  "use strict";
  // ------------------------------------------------------------ small helpers
  function el(tag, attrs, parent) {
    var e = document.createElement(tag);
    for (var k in (attrs || {})) {
      if (k === "text") e.textContent = attrs[k]; else e.setAttribute(k, attrs[k]);
    }
    if (parent) parent.appendChild(e);
    return e;
  }
  function fmt(v, digits) {
    if (v === null || v === undefined || (typeof v === "number" && !isFinite(v))) return "\u2014";
    if (typeof v !== "number") return String(v);
    if (v === 0) return "0";
    return Number(v.toPrecision(digits || 6)).toString();
  }
  function finite(v) { return v !== null && v !== undefined && isFinite(v); }
  function range(values, pad) {
    var lo = Infinity, hi = -Infinity;
    for (var k = 0; k < values.length; k++) {
      var a = values[k];
      for (var m = 0; m < a.length; m++) if (finite(a[m])) { lo = Math.min(lo, a[m]); hi = Math.max(hi, a[m]); }
    }
    if (!isFinite(lo)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-12 * Math.max(1, Math.abs(lo))) { var d = pad === 0 ? 1e-9 : 0.5; lo -= d; hi += d; }
    var p = (pad === undefined ? 0.05 : pad) * (hi - lo);
    return [lo - p, hi + p];
  }
  function download(name, href) {
    var a = el("a", { href: href, download: name });
    document.body.appendChild(a); a.click(); a.remove();
  }
  function csvText(header, rows) {
    var lines = [header.join(",")];
    rows.forEach(function (r) {
      lines.push(r.map(function (v) { return v === null || v === undefined ? "" : String(v); }).join(","));
    });
    return lines.join("\n") + "\n";
  }

  // ------------------------------------------------------------ colours
  // label colours, the most frequent label first (the bifurcation markers keep the saturated KIND colours)
  var PALETTE = ["#9ecae1", "#a1d99b", "#fdd0a2", "#bcbddc", "#fcbba1", "#c7e9c0", "#fdae6b",
    "#6baed6", "#74c476", "#9e9ac8", "#e7ba52", "#ce6dbd", "#de9ed6", "#8ca252", "#cedb9c",
    "#e7969c", "#7b4173", "#637939", "#393b79", "#843c39", "#bd9e39", "#5254a3", "#d6616b"];
  var FIXED = { QP: "#a8a8a8", C: "#303030", P: "#c49c94", unbounded: "#8c0000", failed: "#f2f2f2", unknown: "#f2f2f2",
    "": "#f2f2f2", "0/-": "#e8e8e8" };
  var KIND = { pd: "#d62728", sn: "#1f3fb4", ns: "#b400b4", grazing: "#ff8c00", fold: "#1f3fb4",
    bp: "#2ca02c", corner: "#555555" };
  function kindColor(k) { return KIND[k] || "#000000"; }
  var VIRIDIS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
  function viridis(t) {
    t = Math.min(1, Math.max(0, t)) * (VIRIDIS.length - 1);
    var k = Math.min(VIRIDIS.length - 2, Math.floor(t)), f = t - k, a = VIRIDIS[k], b = VIRIDIS[k + 1];
    return "rgb(" + [0, 1, 2].map(function (c) { return Math.round(a[c] + f * (b[c] - a[c])); }).join(",") + ")";
  }
  var SERIES = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf",
    "#e377c2", "#bcbd22", "#7f7f7f"];

  // ------------------------------------------------------------ plotting
  function niceTicks(lo, hi, n) {
    var span = hi - lo, step = Math.pow(10, Math.floor(Math.log10(span / n)));
    var err = span / n / step;
    step *= err >= 7.5 ? 10 : err >= 3.5 ? 5 : err >= 1.5 ? 2 : 1;
    var out = [];
    for (var v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step) out.push(Math.abs(v) < 1e-12 * span ? 0 : v);
    return out;
  }
  // A plot in the rectangle (x0, y0, w, h) of a canvas's 2-D context.
  function Plot(ctx, box, xr, yr, opt) {
    opt = opt || {};
    this.ctx = ctx; this.box = box; this.xr = xr; this.yr = yr; this.opt = opt;
  }
  Plot.prototype.px = function (x) { var b = this.box; return b[0] + (x - this.xr[0]) / (this.xr[1] - this.xr[0]) * b[2]; };
  Plot.prototype.py = function (y) { var b = this.box; return b[1] + b[3] - (y - this.yr[0]) / (this.yr[1] - this.yr[0]) * b[3]; };
  Plot.prototype.ix = function (p) { var b = this.box; return this.xr[0] + (p - b[0]) / b[2] * (this.xr[1] - this.xr[0]); };
  Plot.prototype.iy = function (p) { var b = this.box; return this.yr[0] + (b[1] + b[3] - p) / b[3] * (this.yr[1] - this.yr[0]); };
  Plot.prototype.axes = function () {
    var c = this.ctx, b = this.box, o = this.opt, self = this;
    c.save();
    c.strokeStyle = "#333"; c.lineWidth = 1; c.fillStyle = "#333";
    c.font = "11px sans-serif";
    c.strokeRect(b[0] + 0.5, b[1] + 0.5, b[2], b[3]);
    c.textAlign = "center"; c.textBaseline = "top";
    niceTicks(this.xr[0], this.xr[1], Math.max(2, Math.floor(b[2] / 70))).forEach(function (v) {
      var x = Math.round(self.px(v)) + 0.5;
      c.beginPath(); c.moveTo(x, b[1] + b[3]); c.lineTo(x, b[1] + b[3] + 4); c.stroke();
      c.fillText(fmt(v, 4), x, b[1] + b[3] + 6);
    });
    c.textAlign = "right"; c.textBaseline = "middle";
    niceTicks(this.yr[0], this.yr[1], Math.max(2, Math.floor(b[3] / 45))).forEach(function (v) {
      var y = Math.round(self.py(v)) + 0.5;
      c.beginPath(); c.moveTo(b[0], y); c.lineTo(b[0] - 4, y); c.stroke();
      c.fillText(fmt(v, 4), b[0] - 6, y);
    });
    c.font = "12px sans-serif";
    if (o.xlabel) { c.textAlign = "center"; c.textBaseline = "bottom"; c.fillText(o.xlabel, b[0] + b[2] / 2, b[1] + b[3] + 34); }
    if (o.ylabel) {
      c.translate(b[0] - 44, b[1] + b[3] / 2); c.rotate(-Math.PI / 2);
      c.textAlign = "center"; c.textBaseline = "top"; c.fillText(o.ylabel, 0, 0);
    }
    c.restore();
  };
  Plot.prototype.clip = function () {
    var b = this.box; this.ctx.save(); this.ctx.beginPath(); this.ctx.rect(b[0], b[1], b[2], b[3]); this.ctx.clip();
  };
  Plot.prototype.unclip = function () { this.ctx.restore(); };
  Plot.prototype.line = function (xs, ys, style) {
    var c = this.ctx, s = style || {}, open = false;
    c.save(); c.strokeStyle = s.color || "#1f77b4"; c.lineWidth = s.width || 1.5;
    c.setLineDash(s.dash || []);
    c.beginPath();
    for (var k = 0; k < xs.length; k++) {
      if (!finite(xs[k]) || !finite(ys[k])) { open = false; continue; }
      var x = this.px(xs[k]), y = this.py(ys[k]);
      if (open) c.lineTo(x, y); else { c.moveTo(x, y); open = true; }
    }
    c.stroke(); c.restore();
  };
  Plot.prototype.hline = function (y, style) { this.line([this.xr[0], this.xr[1]], [y, y], style); };
  Plot.prototype.vline = function (x, style) { this.line([x, x], [this.yr[0], this.yr[1]], style); };
  Plot.prototype.dot = function (x, y, r, color, stroke) {
    if (!finite(x) || !finite(y)) return;
    var c = this.ctx; c.beginPath(); c.arc(this.px(x), this.py(y), r, 0, 2 * Math.PI);
    c.fillStyle = color; c.fill();
    if (stroke) { c.strokeStyle = stroke; c.lineWidth = 1; c.stroke(); }
  };
  Plot.prototype.legend = function (items, at) {
    var c = this.ctx, b = this.box, x = at ? at[0] : b[0] + 8, y = at ? at[1] : b[1] + 8;
    c.save(); c.font = "11px sans-serif"; c.textBaseline = "middle"; c.textAlign = "left";
    items.forEach(function (it, k) {
      var yy = y + 14 * k + 5;
      c.fillStyle = it.color;
      if (it.box) c.fillRect(x, yy - 5, 14, 10);
      else { c.fillRect(x, yy - 1, 14, 2.5); }
      if (it.box) { c.strokeStyle = "#777"; c.lineWidth = 0.5; c.strokeRect(x, yy - 5, 14, 10); }
      c.fillStyle = "#222"; c.fillText(it.text, x + 18, yy);
    });
    c.restore();
  };
  function canvasPanel(parent, id, title, w, h, tools) {
    var p = el("section", { "class": "panel", id: id + "-panel" }, parent);
    var h2 = el("h2", {}, p);
    el("span", { text: title, id: id + "-title" }, h2);
    var t = el("span", { "class": "tools" }, h2);
    var cv = el("canvas", { id: id, width: w, height: h }, p);
    var png = el("button", { type: "button", text: "PNG", title: "download this panel as PNG" }, t);
    png.addEventListener("click", function () { download(id + ".png", cv.toDataURL("image/png")); });
    (tools || []).forEach(function (tool) {
      var b = el("button", { type: "button", text: tool[0], title: tool[2] || "" }, t);
      b.addEventListener("click", tool[1]);
    });
    return { panel: p, canvas: cv, ctx: cv.getContext("2d"), titleEl: document.getElementById(id + "-title") };
  }
  function clear(pn) { pn.ctx.clearRect(0, 0, pn.canvas.width, pn.canvas.height); pn.ctx.fillStyle = "#fff"; pn.ctx.fillRect(0, 0, pn.canvas.width, pn.canvas.height); }
  function table(parent, rows) {
    parent.textContent = "";
    var t = el("table", {}, parent);
    rows.forEach(function (r) {
      var tr = el("tr", {}, t);
      el("td", { text: r[0] }, tr);
      var td = el("td", { text: r[1] }, tr);
      if (r[2]) td.setAttribute("data-key", r[2]);
    });
    return t;
  }

  // ------------------------------------------------------------ orbit panels (maps and FRCs)
  // lam(tau) over P periods: tau in periods T, the +-b lines and the contact intervals shaded
  function drawOrbit(pn, lam, perPeriod, P, b, title) {
    clear(pn);
    var n = lam.length, ts = new Array(n);
    for (var k = 0; k < n; k++) ts[k] = k / perPeriod;
    var yr = range([lam, b !== null ? [b, -b] : []], 0.08);
    var box = [60, 12, pn.canvas.width - 75, pn.canvas.height - 56];
    var p = new Plot(pn.ctx, box, [0, P], yr, { xlabel: "\u03c4 / T", ylabel: "\u03bb" });
    var intervals = 0, drive = 0, back = 0;
    if (b !== null) for (var s = 0; s + 1 < n; s++) {     // the time fractions in contact
      var mid = 0.5 * (lam[s] + lam[s + 1]);
      if (mid > b) drive++; else if (mid < -b) back++;
    }
    p.clip();
    if (b !== null) {
      // contact: lam > b (drive side) or lam < -b (back side)
      [[1, "rgba(31,119,180,0.14)"], [-1, "rgba(214,39,40,0.14)"]].forEach(function (side) {
        var start = null;
        for (var k = 0; k <= n; k++) {
          var inside = k < n && side[0] * lam[k] > b;
          if (inside && start === null) start = k;
          if (!inside && start !== null) {
            intervals++;
            var x0 = p.px(ts[start]), x1 = p.px(ts[Math.min(k, n - 1)]);
            pn.ctx.fillStyle = side[1]; pn.ctx.fillRect(x0, box[1], Math.max(x1 - x0, 1), box[3]);
            start = null;
          }
        }
      });
    }
    for (var q = 1; q < P; q++) p.vline(q, { color: "#bbb", width: 1, dash: [2, 3] });
    if (b !== null) { p.hline(b, { color: "#555", width: 1, dash: [6, 4] }); p.hline(-b, { color: "#555", width: 1, dash: [6, 4] }); }
    p.line(ts, lam, { color: "#1d2330", width: 1.4 });
    p.unclip();
    p.axes();
    if (b !== null) p.legend([{ color: "rgba(31,119,180,0.4)", text: "drive-side contact \u03bb > b", box: true },
      { color: "rgba(214,39,40,0.4)", text: "back-side contact \u03bb < \u2212b", box: true }], [box[0] + 6, box[1] + 4]);
    pn.titleEl.textContent = title;
    return { periods: P, samples: n, perPeriod: perPeriod, contactIntervals: intervals, b: b,
      driveFraction: drive / (n - 1), backFraction: back / (n - 1),
      lamMin: Math.min.apply(null, lam), lamMax: Math.max.apply(null, lam) };
  }
  function drawPhase(pn, lam, dlam, perPeriod, P, b, title) {
    clear(pn);
    var box = [60, 12, pn.canvas.width - 75, pn.canvas.height - 56];
    var p = new Plot(pn.ctx, box, range([lam, b !== null ? [b, -b] : []], 0.08), range([dlam], 0.08),
      { xlabel: "\u03bb", ylabel: "\u03bb\u2032" });
    p.clip();
    if (b !== null) { p.vline(b, { color: "#555", width: 1, dash: [6, 4] }); p.vline(-b, { color: "#555", width: 1, dash: [6, 4] }); }
    p.line(lam, dlam, { color: "#1f77b4", width: 1.2 });
    var pts = 0;
    for (var q = 0; q < P; q++) { p.dot(lam[q * perPeriod], dlam[q * perPeriod], 4, "#d62728", "#fff"); pts++; }
    p.unclip(); p.axes();
    p.legend([{ color: "#d62728", text: "Poincar\u00e9 points (\u03c4 = kT)", box: true }], [box[0] + 6, box[1] + 4]);
    pn.titleEl.textContent = title;
    return { poincare: pts };
  }
  function drawMultipliers(pn, mu, title) {
    clear(pn);
    var w = pn.canvas.width, h = pn.canvas.height, r = 1.15;
    mu.forEach(function (z) { if (z) r = Math.max(r, 1.08 * Math.hypot(z[0], z[1])); });
    var side = Math.min(w - 70, h - 56), box = [55 + (w - 70 - side) / 2, 12, side, side];
    var p = new Plot(pn.ctx, box, [-r, r], [-r, r], { xlabel: "Re \u03bc", ylabel: "Im \u03bc" });
    p.clip();
    var c = pn.ctx, n = 0, maxAbs = 0;
    c.beginPath(); c.arc(p.px(0), p.py(0), p.px(1) - p.px(0), 0, 2 * Math.PI);
    c.strokeStyle = "#555"; c.lineWidth = 1; c.setLineDash([5, 4]); c.stroke(); c.setLineDash([]);
    p.hline(0, { color: "#ddd", width: 1 }); p.vline(0, { color: "#ddd", width: 1 });
    mu.forEach(function (z) {
      if (!z) return;
      var a = Math.hypot(z[0], z[1]); maxAbs = Math.max(maxAbs, a); n++;
      p.dot(z[0], z[1], 4, a > 1 + 1e-6 ? "#d62728" : "#1f77b4", "#fff");
    });
    p.unclip(); p.axes();
    pn.titleEl.textContent = title + " (max |\u03bc| = " + fmt(maxAbs, 5) + ")";
    return { count: n, maxAbs: maxAbs };
  }
  function emptyPanel(pn, text) {
    clear(pn); pn.ctx.fillStyle = "#777"; pn.ctx.font = "13px sans-serif"; pn.ctx.textAlign = "center";
    pn.ctx.fillText(text, pn.canvas.width / 2, pn.canvas.height / 2);
  }

  return { el: el, fmt: fmt, finite: finite, range: range, download: download, csvText: csvText, PALETTE: PALETTE, FIXED: FIXED, kindColor: kindColor, viridis: viridis, SERIES: SERIES, Plot: Plot, canvasPanel: canvasPanel, clear: clear, table: table, drawOrbit: drawOrbit, drawPhase: drawPhase, drawMultipliers: drawMultipliers, emptyPanel: emptyPanel };
})();
