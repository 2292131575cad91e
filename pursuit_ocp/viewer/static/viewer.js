/* pursuit_ocp mission viewer: replays a run (open loop, closed loop, or a comparison).
   Data: #mission-data (the result JSON) and #scene-data (the true paths). Needs plot.js.
   Test hook: window.pursuitViewer.state() -> {t, replan, plan: {x, y}, method}. */
(function () {
  "use strict";
  const data = JSON.parse(document.getElementById("mission-data").textContent);
  const scene = JSON.parse(document.getElementById("scene-data").textContent);
  const RUN_COLOURS = ["#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
                       "#bcbd22", "#7f7f7f"];
  const OBSTACLE_COLOURS = ["#d62728", "#a05d00", "#555555", "#b8860b", "#c71585", "#008080"];
  const TARGET = "#2ca02c";
  const $ = function (id) { return document.getElementById(id); };

  // ---- data ------------------------------------------------------------------------
  function unwrap(a) {
    const out = a.slice();
    for (let i = 1; i < out.length; i++) {
      let d = out[i] - out[i - 1];
      while (d > Math.PI) { d -= 2 * Math.PI; } while (d < -Math.PI) { d += 2 * Math.PI; }
      out[i] = out[i - 1] + d;
    }
    return out;
  }
  function truthAt(path, t) {
    return [PV.interp(scene.t, path.x, t), PV.interp(scene.t, path.y, t)];
  }
  /** The time series of the panels: v, omega, distance to the target, clearances. */
  function seriesOf(track) {
    const t = track.t, n = t.length, th = unwrap(track.theta), s = { t: t, v: track.v };
    s.omega = t.map(function (_, i) {
      const j = Math.min(i, n - 2);
      return n < 2 ? 0 : (th[j + 1] - th[j]) / (t[j + 1] - t[j] || 1);
    });
    s.dist = t.map(function (ti, i) {
      const p = truthAt(scene.target, ti);
      return Math.hypot(track.x[i] - p[0], track.y[i] - p[1]);
    });
    scene.obstacles.forEach(function (o) {
      s["clear:" + o.name] = t.map(function (ti, i) {
        const p = truthAt(o, ti);
        return Math.hypot(track.x[i] - p[0], track.y[i] - p[1]) - o.margin;
      });
    });
    return s;
  }
  function runOf(name, r, i) {
    const track = r.executed || r.plan || { t: [], x: [], y: [], v: [], theta: [] };
    return { name: name, colour: RUN_COLOURS[i % RUN_COLOURS.length], visible: true,
             track: track, replans: Array.isArray(r.replans) ? r.replans : null,
             openPlan: r.executed ? null : r.plan, outcome: r.outcome, series: seriesOf(track) };
  }
  const runs = data.methods
    ? Object.keys(data.methods).map(function (k, i) { return runOf(k, data.methods[k], i); })
    : [runOf(data.scenario || scene.name, data, 0)];
  const tEnd = Math.max.apply(null, runs.map(function (r) {
    return r.track.t.length ? r.track.t[r.track.t.length - 1] : 0; }).concat([1e-6]));
  let T = 0, selected = 0, playing = false, lastFrame = null;

  /** Index of the replan in force at time t (the last one made at or before t), or null. */
  function replanAt(run, t) {
    if (!run.replans || !run.replans.length) return null;
    let k = null;
    for (let i = 0; i < run.replans.length; i++) if (run.replans[i].t <= t + 1e-9) k = i;
    return k;
  }
  /** The plan drawn at time t for a run: {x, y} (empty when the JSON has no plans). */
  function planAt(run, t) {
    const k = replanAt(run, t);
    if (k !== null && run.replans[k].plan) return run.replans[k].plan;
    if (run.openPlan) return run.openPlan;
    return { t: [], x: [], y: [] };
  }

  // ---- the plan view ------------------------------------------------------------------
  const planSvg = $("plan");
  const plan = new PV.Axes(planSvg, { x: 44, y: 8, w: 588, h: 446 });
  const planDyn = PV.el(plan.front, "g");
  function planHome() {
    const xs = [[scene.start[0]], scene.target.x], ys = [[scene.start[1]], scene.target.y];
    runs.forEach(function (r) { xs.push(r.track.x); ys.push(r.track.y); });
    scene.obstacles.forEach(function (o) { xs.push(o.x); ys.push(o.y); });
    plan.fitEqual(PV.extent(xs, 0.06), PV.extent(ys, 0.06));
  }
  function drawPlanStatic() {
    plan.back.replaceChildren(); plan.data.replaceChildren();
    plan.drawAxes("x [m]", "y [m]");
    scene.obstacles.forEach(function (o, i) {
      plan.line(o.x, o.y, { class: "truth", stroke: OBSTACLE_COLOURS[i % 6] });
    });
    plan.line(scene.target.x, scene.target.y, { class: "truth", stroke: TARGET });
    plan.dot(scene.start[0], scene.start[1], 4, { fill: "#000" }, plan.data);
    runs.forEach(function (r) {
      if (r.visible) plan.line(r.track.x, r.track.y, { class: "executed-ahead", stroke: r.colour });
    });
  }
  function upTo(track, t) {
    const xs = [], ys = [];
    for (let i = 0; i < track.t.length && track.t[i] <= t + 1e-12; i++) { xs.push(track.x[i]); ys.push(track.y[i]); }
    xs.push(PV.interp(track.t, track.x, t)); ys.push(PV.interp(track.t, track.y, t));
    return [xs, ys];
  }
  function drawPlanAt(t) {
    planDyn.replaceChildren();
    const g = planDyn;
    scene.obstacles.forEach(function (o, i) {
      const p = truthAt(o, t), c = OBSTACLE_COLOURS[i % 6];
      plan.circle(p[0], p[1], o.margin, { class: "margin", fill: c, stroke: c }, g);
      plan.dot(p[0], p[1], 3, { fill: c }, g);
      PV.el(g, "text", { x: plan.sx(p[0]) + 6, y: plan.sy(p[1]) - 6, class: "label", fill: c }, o.name);
    });
    const tp = truthAt(scene.target, t);
    plan.circle(tp[0], tp[1], scene.intercept_radius, { class: "predicted-margin", stroke: TARGET }, g);
    plan.dot(tp[0], tp[1], 4, { fill: TARGET }, g);
    const run = runs[selected], k = replanAt(run, t), r = k === null ? null : run.replans[k];
    if (r && r.predicted) drawPredicted(r.predicted, t, g);
    if (r && r.rejected_plan) plan.line(r.rejected_plan.x, r.rejected_plan.y, { class: "rejected" }, g);
    const p = planAt(run, t);
    plan.line(p.x, p.y, { class: "plan-in-force", stroke: run.colour }, g);
    runs.forEach(function (q) {
      if (!q.visible || !q.track.t.length) return;
      const xy = upTo(q.track, t);
      plan.line(xy[0], xy[1], { class: "executed", stroke: q.colour }, g);
      const x = xy[0][xy[0].length - 1], y = xy[1][xy[1].length - 1];
      const th = PV.interp(q.track.t, q.track.theta, t);
      plan.dot(x, y, 5, { fill: q.colour, stroke: "#fff" }, g);
      PV.el(g, "line", { x1: plan.sx(x), y1: plan.sy(y), x2: plan.sx(x) + 12 * Math.cos(th),
                          y2: plan.sy(y) - 12 * Math.sin(th), stroke: q.colour, "stroke-width": 2 });
    });
  }
  function drawPredicted(pred, t, g) {
    const tg = pred.target;
    plan.line(tg.x, tg.y, { class: "predicted", stroke: TARGET }, g);
    scene.obstacles.forEach(function (o, i) {
      const q = pred.obstacles[o.name];
      if (!q) return;
      const c = OBSTACLE_COLOURS[i % 6];
      plan.line(q.x, q.y, { class: "predicted", stroke: c }, g);
      const m = Array.isArray(q.margin) ? PV.interp(q.t, q.margin, t) : q.margin;
      const x = PV.interp(q.t, q.x, t), y = PV.interp(q.t, q.y, t);
      if (x !== null && y !== null && m !== null) {
        plan.circle(x, y, m, { class: "predicted-margin", stroke: c }, g);
      }
    });
  }
  function planHover(evt) {
    const p = PV.pointer(planSvg, evt), x = plan.ix(p.x), y = plan.iy(p.y);
    let text = "x " + PV.fmt(x) + " m, y " + PV.fmt(y) + " m";
    let best = null;
    runs.forEach(function (r) {
      if (!r.visible) return;
      for (let i = 0; i < r.track.t.length; i++) {
        const d = Math.hypot(plan.sx(r.track.x[i]) - p.x, plan.sy(r.track.y[i]) - p.y);
        if (d < 10 && (!best || d < best.d)) best = { d: d, r: r, i: i };
      }
    });
    if (best) {
      const tr = best.r.track, i = best.i;
      text += "\n" + best.r.name + ": t " + PV.fmt(tr.t[i]) + " s, v " + PV.fmt(tr.v[i]) +
              " m/s, (" + PV.fmt(tr.x[i]) + ", " + PV.fmt(tr.y[i]) + ")";
    }
    PV.hover($("plan-hover"), evt, text);
  }

  // ---- the time panels ----------------------------------------------------------------
  const PANELS = [{ key: "v", label: "v [m/s]" }, { key: "omega", label: "\u03c9 [rad/s]" },
                  { key: "dist", label: "distance to target [m]" }].concat(
    scene.obstacles.map(function (o) {
      return { key: "clear:" + o.name, label: "clearance to " + o.name + " [m]", zero: true }; }));
  const tView = [0, tEnd];
  const panels = PANELS.map(function (spec) {
    const div = document.createElement("div");
    div.className = "panel";
    $("panels").appendChild(div);
    const svg = PV.el(div, "svg", { viewBox: "0 0 420 124", role: "img", "aria-label": spec.label });
    const hov = document.createElement("div");
    hov.className = "hover"; div.appendChild(hov);
    const ax = new PV.Axes(svg, { x: 46, y: 6, w: 366, h: 92 });
    const panel = { spec: spec, svg: svg, ax: ax, hover: hov, cursor: null };
    const z = PV.zoomable(svg, function () { return ax; },
      function () { tView[0] = 0; tView[1] = tEnd; }, function () {
        tView[0] = ax.x[0]; tView[1] = ax.x[1]; drawPanels(); }, true);
    svg.addEventListener("mousemove", function (evt) { panelHover(panel, evt); });
    svg.addEventListener("mouseleave", function () { hov.style.display = "none"; });
    svg.addEventListener("click", function (evt) {
      if (z.dragged()) return;
      setTime(ax.ix(PV.pointer(svg, evt).x));
    });
    return panel;
  });
  function drawPanels() {
    panels.forEach(function (p) {
      const ax = p.ax, key = p.spec.key, vis = runs.filter(function (r) { return r.visible; });
      ax.clear();
      ax.x = tView.slice();
      ax.y = PV.extent(vis.map(function (r) { return r.series[key]; }).concat(
        p.spec.zero ? [[0]] : []), 0.08);
      ax.drawAxes(p === panels[panels.length - 1] ? "t [s]" : "", p.spec.label);
      if (p.spec.zero) PV.el(ax.data, "line", { x1: ax.box.x, x2: ax.box.x + ax.box.w,
                                                 y1: ax.sy(0), y2: ax.sy(0), class: "zero" });
      vis.forEach(function (r) {
        ax.line(r.series.t, r.series[key], { stroke: r.colour, fill: "none", "stroke-width": 1.5 });
      });
      p.cursor = PV.el(ax.front, "line", { y1: ax.box.y, y2: ax.box.y + ax.box.h, class: "cursor" });
    });
    drawCursors();
  }
  function drawCursors() {
    panels.forEach(function (p) {
      const x = p.ax.sx(T);
      p.cursor.setAttribute("x1", x); p.cursor.setAttribute("x2", x);
    });
  }
  function panelHover(p, evt) {
    const t = p.ax.ix(PV.pointer(p.svg, evt).x);
    const lines = ["t " + PV.fmt(t) + " s"];
    runs.forEach(function (r) {
      if (r.visible) lines.push(r.name + ": " + PV.fmt(PV.interp(r.series.t, r.series[p.spec.key], t)));
    });
    PV.hover(p.hover, evt, lines.join("\n"));
  }

  // ---- time, readout, legend, play ----------------------------------------------------
  function readout(t) {
    const run = runs[selected], k = replanAt(run, t);
    let text = "t = " + t.toFixed(3) + " s";
    if (runs.length > 1) text += " \u00b7 " + run.name;
    if (k !== null) {
      const r = run.replans[k];
      text += " \u00b7 replan " + (k + 1) + "/" + run.replans.length + " at " + r.t.toFixed(3) +
        " s (" + (r.fallback ? "fallback" : "adopted") + (r.warm_start ? ", warm" : "") +
        (r.multistart ? ", multi-start" : "") + "), solve " + (1e3 * r.solve_time_s).toFixed(1) + " ms";
    } else if (run.openPlan && run.openPlan.solver) {
      text += " \u00b7 open-loop plan, solve " + (1e3 * run.openPlan.solver.solve_time_s).toFixed(1) + " ms";
    }
    return text;
  }
  function setTime(t) {
    T = Math.min(Math.max(+t || 0, 0), tEnd);
    const slider = $("time");
    if (Math.abs(+slider.value - T) > 1e-12) slider.value = String(T);
    $("time-readout").textContent = readout(T);
    drawPlanAt(T);
    drawCursors();
  }
  function buildLegend() {
    const legend = $("legend");
    runs.forEach(function (r, i) {
      const item = document.createElement("span");
      item.className = "legend-item"; item.dataset.method = r.name;
      item.title = "show or hide " + r.name;
      item.innerHTML = '<span class="swatch"></span>';
      item.firstChild.style.background = r.colour;
      item.appendChild(document.createTextNode(r.name + (r.outcome ? " (" + r.outcome + ")" : "")));
      item.addEventListener("click", function () {
        r.visible = !r.visible; item.classList.toggle("off", !r.visible); redraw();
      });
      legend.appendChild(item);
      if (runs.length > 1) item.dataset.index = String(i);
    });
    if (runs.length > 1) {
      const sel = document.createElement("select");
      sel.id = "method"; sel.setAttribute("aria-label", "whose plans and predictions to show");
      runs.forEach(function (r, i) { sel.add(new Option("plans of " + r.name, String(i))); });
      sel.addEventListener("change", function () { selected = +sel.value; setTime(T); });
      legend.appendChild(sel);
    }
  }
  function frame(now) {
    if (!playing) return;
    if (lastFrame !== null) setTime(T + (now - lastFrame) / 1e3);
    lastFrame = now;
    if (T >= tEnd) { togglePlay(); return; }
    requestAnimationFrame(frame);
  }
  function togglePlay() {
    playing = !playing; lastFrame = null;
    $("play").textContent = playing ? "\u275a\u275a pause" : "\u25b6 play";
    if (playing) { if (T >= tEnd) setTime(0); requestAnimationFrame(frame); }
  }
  function redraw() { drawPlanStatic(); drawPanels(); setTime(T); }

  // ---- wiring -------------------------------------------------------------------------
  const slider = $("time");
  slider.max = String(tEnd);
  slider.step = "any";
  slider.addEventListener("input", function () { setTime(+slider.value); });
  $("play").addEventListener("click", togglePlay);
  PV.zoomable(planSvg, function () { return plan; }, planHome, redraw, false);
  planSvg.addEventListener("mousemove", planHover);
  planSvg.addEventListener("mouseleave", function () { $("plan-hover").style.display = "none"; });
  function zoomButton(id, f) {
    $(id).addEventListener("click", function () {
      PV.zoomAt(plan, (plan.x[0] + plan.x[1]) / 2, (plan.y[0] + plan.y[1]) / 2, f, false); redraw(); });
  }
  zoomButton("zoom-in", 1 / 1.5); zoomButton("zoom-out", 1.5);
  $("zoom-reset").addEventListener("click", function () { planHome(); redraw(); });
  const closed = runs.some(function (r) { return r.replans; });
  $("subtitle").textContent = (closed ? "closed loop" : "open loop") + " \u00b7 T_int " +
    scene.t_int + " s \u00b7 " + scene.obstacles.length + " obstacle(s) \u00b7 dashed: true paths; " +
    "dotted: predicted at the replan in force; thick dashed: the plan in force";
  buildLegend();
  planHome();
  redraw();

  window.pursuitViewer = {
    ready: false,
    /** What is drawn at the slider's time: {t, replan (index or null), plan: {x, y}, method}. */
    state: function () {
      const run = runs[selected], p = planAt(run, T);
      return { t: T, replan: replanAt(run, T), method: run.name,
               plan: { x: p.x.slice(), y: p.y.slice() } };
    },
    setTime: setTime,
  };
  window.pursuitViewer.ready = true;
})();
