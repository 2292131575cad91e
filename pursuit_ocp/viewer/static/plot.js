/* pursuit_ocp viewer: a small SVG plotting kit (axes, ticks, lines, zoom, hover).
   No dependencies and no network access; inlined into every page by pursuit_ocp.viewer. */
"use strict";
var PV = (function () {
  const NS = "http://www.w3.org/2000/svg";
  let clipCount = 0;

  /** Create an SVG element `name` with attributes under `parent` (if given). */
  function el(parent, name, attrs, text) {
    const e = document.createElementNS(NS, name);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }

  /** About `n` round tick values in [lo, hi]. */
  function ticks(lo, hi, n) {
    const span = hi - lo;
    if (!(span > 0)) return [lo];
    const raw = span / n, mag = Math.pow(10, Math.floor(Math.log10(raw))), r = raw / mag;
    const step = mag * (r < 1.5 ? 1 : r < 3 ? 2 : r < 7 ? 5 : 10);
    const out = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step) {
      out.push(Math.abs(v) < 1e-9 * step ? 0 : v);
    }
    return out;
  }

  /** A number as at most 4 significant digits. */
  function fmt(v) {
    if (v === null || v === undefined || !isFinite(v)) return "n/a";
    const a = Math.abs(v);
    return a === 0 ? "0" : (a >= 1e5 || a < 1e-3) ? v.toExponential(2) : String(+v.toPrecision(4));
  }

  /** [lo, hi] of the finite values of some arrays, padded by `pad` of the span. */
  function extent(arrays, pad) {
    let lo = Infinity, hi = -Infinity;
    for (const a of arrays) {
      for (const v of a) {
        if (v !== null && isFinite(v)) { if (v < lo) lo = v; if (v > hi) hi = v; }
      }
    }
    if (!(lo <= hi)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-9) { lo -= 0.5; hi += 0.5; }
    const p = (hi - lo) * (pad || 0);
    return [lo - p, hi + p];
  }

  /** Linear interpolation of (ts, vs) at t (ts increasing; held at the ends). */
  function interp(ts, vs, t) {
    const n = ts.length;
    if (n === 0) return null;
    if (t <= ts[0]) return vs[0];
    if (t >= ts[n - 1]) return vs[n - 1];
    let lo = 0, hi = n - 1;
    while (hi - lo > 1) { const m = (lo + hi) >> 1; if (ts[m] <= t) lo = m; else hi = m; }
    const a = vs[lo], b = vs[hi];
    if (a === null || b === null) return null;
    const w = (t - ts[lo]) / (ts[hi] - ts[lo] || 1);
    return a + w * (b - a);
  }

  /** Axes in an SVG: a data box in viewBox units, linear scales, a clipped data layer. */
  class Axes {
    constructor(svg, box) {
      this.svg = svg; this.box = box; this.x = [0, 1]; this.y = [0, 1];
      this.clipId = "pv-clip-" + (++clipCount);
      const defs = el(svg, "defs");
      const cp = el(defs, "clipPath", { id: this.clipId });
      el(cp, "rect", { x: box.x, y: box.y, width: box.w, height: box.h });
      this.back = el(svg, "g");
      this.data = el(svg, "g", { "clip-path": "url(#" + this.clipId + ")" });
      this.front = el(svg, "g", { "clip-path": "url(#" + this.clipId + ")" });
    }
    sx(v) { return this.box.x + (v - this.x[0]) / (this.x[1] - this.x[0]) * this.box.w; }
    sy(v) { return this.box.y + this.box.h - (v - this.y[0]) / (this.y[1] - this.y[0]) * this.box.h; }
    ix(px) { return this.x[0] + (px - this.box.x) / this.box.w * (this.x[1] - this.x[0]); }
    iy(py) { return this.y[0] + (this.box.y + this.box.h - py) / this.box.h * (this.y[1] - this.y[0]); }
    /** Viewbox units per data unit along x. */
    scale() { return this.box.w / (this.x[1] - this.x[0]); }
    /** Show [x0, x1] x [y0, y1] with one scale for both (the larger span wins). */
    fitEqual(xr, yr) {
      const s = Math.min(this.box.w / (xr[1] - xr[0]), this.box.h / (yr[1] - yr[0]));
      const cx = (xr[0] + xr[1]) / 2, cy = (yr[0] + yr[1]) / 2;
      const hw = this.box.w / s / 2, hh = this.box.h / s / 2;
      this.x = [cx - hw, cx + hw]; this.y = [cy - hh, cy + hh];
    }
    clear() { for (const g of [this.back, this.data, this.front]) g.replaceChildren(); }
    /** Grid, ticks and labels on the back layer. */
    drawAxes(xlabel, ylabel) {
      const b = this.box, g = this.back;
      for (const v of ticks(this.x[0], this.x[1], 6)) {
        const px = this.sx(v);
        el(g, "line", { x1: px, x2: px, y1: b.y, y2: b.y + b.h, class: "grid" });
        el(g, "text", { x: px, y: b.y + b.h + 12, "text-anchor": "middle", class: "tick" }, fmt(v));
      }
      for (const v of ticks(this.y[0], this.y[1], 4)) {
        const py = this.sy(v);
        el(g, "line", { x1: b.x, x2: b.x + b.w, y1: py, y2: py, class: "grid" });
        el(g, "text", { x: b.x - 4, y: py + 4, "text-anchor": "end", class: "tick" }, fmt(v));
      }
      el(g, "rect", { x: b.x, y: b.y, width: b.w, height: b.h, class: "axis" });
      if (xlabel) el(g, "text", { x: b.x + b.w, y: b.y + b.h + 24, "text-anchor": "end", class: "label" }, xlabel);
      if (ylabel) el(g, "text", { x: b.x + 4, y: b.y + 13, class: "label" }, ylabel);
    }
    /** A polyline through (xs[i], ys[i]) on `layer`, broken at null values. */
    line(xs, ys, attrs, layer) {
      let d = "", pen = false;
      for (let i = 0; i < xs.length; i++) {
        if (xs[i] === null || ys[i] === null) { pen = false; continue; }
        d += (pen ? "L" : "M") + this.sx(xs[i]).toFixed(2) + " " + this.sy(ys[i]).toFixed(2);
        pen = true;
      }
      return el(layer || this.data, "path", Object.assign({ d: d }, attrs));
    }
    /** A circle of radius `r` in data units (equal axes) around (x, y). */
    circle(x, y, r, attrs, layer) {
      return el(layer || this.front, "circle", Object.assign(
        { cx: this.sx(x), cy: this.sy(y), r: Math.max(r * this.scale(), 0) }, attrs));
    }
    /** A dot of `px` viewBox units around (x, y). */
    dot(x, y, px, attrs, layer) {
      return el(layer || this.front, "circle", Object.assign({ cx: this.sx(x), cy: this.sy(y), r: px }, attrs));
    }
  }

  /** The pointer's position in the SVG's viewBox units. */
  function pointer(svg, evt) {
    const p = svg.createSVGPoint();
    p.x = evt.clientX; p.y = evt.clientY;
    return p.matrixTransform(svg.getScreenCTM().inverse());
  }

  /** Wheel zoom about the pointer, drag to pan, double-click to reset (`xOnly`: time axes).
      `view()` returns the axes to change, `reset()` restores, `changed()` redraws. */
  function zoomable(svg, view, reset, changed, xOnly) {
    let drag = null;
    svg.addEventListener("wheel", function (evt) {
      evt.preventDefault();
      const ax = view(), p = pointer(svg, evt), f = evt.deltaY < 0 ? 1 / 1.2 : 1.2;
      zoomAt(ax, ax.ix(p.x), ax.iy(p.y), f, xOnly);
      changed();
    }, { passive: false });
    svg.addEventListener("pointerdown", function (evt) {
      drag = { p: pointer(svg, evt), x: view().x.slice(), y: view().y.slice(), moved: false };
    });
    svg.addEventListener("pointermove", function (evt) {
      if (!drag || !(evt.buttons & 1)) { drag = null; return; }
      const ax = view(), p = pointer(svg, evt);
      const dx = (p.x - drag.p.x) / ax.box.w * (drag.x[1] - drag.x[0]);
      const dy = (p.y - drag.p.y) / ax.box.h * (drag.y[1] - drag.y[0]);
      if (Math.abs(p.x - drag.p.x) + Math.abs(p.y - drag.p.y) > 3) drag.moved = true;
      if (!drag.moved) return;
      ax.x = [drag.x[0] - dx, drag.x[1] - dx];
      if (!xOnly) ax.y = [drag.y[0] + dy, drag.y[1] + dy];
      changed();
    });
    svg.addEventListener("pointerup", function () { drag = null; });
    svg.addEventListener("dblclick", function () { reset(); changed(); });
    return { dragged: function () { return drag !== null && drag.moved; } };
  }

  /** Scale the axes' view by `f` about (cx, cy) in data units. */
  function zoomAt(ax, cx, cy, f, xOnly) {
    ax.x = [cx + (ax.x[0] - cx) * f, cx + (ax.x[1] - cx) * f];
    if (!xOnly) ax.y = [cy + (ax.y[0] - cy) * f, cy + (ax.y[1] - cy) * f];
  }

  /** Show the hover box `div` with `text` near the pointer (CSS pixels in its parent). */
  function hover(div, evt, text) {
    if (!text) { div.style.display = "none"; return; }
    const r = div.parentElement.getBoundingClientRect();
    div.textContent = text;
    div.style.display = "block";
    const x = evt.clientX - r.left + 14, y = evt.clientY - r.top + 14;
    div.style.left = Math.min(x, r.width - div.offsetWidth - 4) + "px";
    div.style.top = y + "px";
  }

  return { el, ticks, fmt, extent, interp, Axes, pointer, zoomable, zoomAt, hover };
})();
