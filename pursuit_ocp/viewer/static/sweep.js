/* pursuit_ocp sweep page: RMSTE against CE of every finished point, the Pareto front joined.
   Data: #sweep-data {keys, rows, front}. Needs plot.js. Hover: the point's weights (swept
   keys); click: its row. Test hook: window.pursuitViewer.ready. */
(function () {
  "use strict";
  const data = JSON.parse(document.getElementById("sweep-data").textContent);
  const svg = document.getElementById("pareto"), tip = document.getElementById("tooltip");
  const ax = new PV.Axes(svg, { x: 56, y: 10, w: 570, h: 430 });
  const front = new Set(data.front);
  let chosen = null;

  function weights(row) {
    return data.keys.map(function (k) { return k + " = " + JSON.stringify(row[k]); }).join("\n");
  }
  function home() {
    ax.x = PV.extent([data.rows.map(function (r) { return r.rmste; })], 0.08);
    ax.y = PV.extent([data.rows.map(function (r) { return r.ce; })], 0.08);
  }
  function draw() {
    ax.clear();
    ax.drawAxes("RMSTE [m]", "CE [m\u00b2/s]");
    const f = data.front.map(function (i) { return data.rows[i]; });
    const xs = [], ys = [];
    f.forEach(function (r, j) {
      if (j > 0) { xs.push(r.rmste); ys.push(f[j - 1].ce); }
      xs.push(r.rmste); ys.push(r.ce);
    });
    ax.line(xs, ys, { stroke: "#1f77b4", fill: "none", "stroke-width": 1.5 });
    data.rows.forEach(function (r, i) {
      const kept = r.kept_margins !== false;
      const c = ax.dot(r.rmste, r.ce, front.has(i) ? 6 : 4, {
        fill: front.has(i) ? "#1f77b4" : kept ? "#9ecae1" : "#d62728",
        class: "pt" + (front.has(i) ? " front" : "") + (i === chosen ? " selected" : ""),
        "data-index": String(i) });
      c.addEventListener("mouseenter", function (evt) {
        PV.hover(tip, evt, weights(r) + "\nRMSTE " + PV.fmt(r.rmste) + " m, CE " + PV.fmt(r.ce) +
                 (front.has(i) ? "\n(on the Pareto front)" : "") + (kept ? "" : "\n(margin violated)"));
      });
      c.addEventListener("mouseleave", function () { tip.style.display = "none"; });
      c.addEventListener("click", function () { chosen = i; showRow(r); draw(); });
    });
  }
  function showRow(row) {
    const box = document.getElementById("row");
    box.replaceChildren();
    const h = document.createElement("h2");
    h.textContent = "point " + (data.rows.indexOf(row) + 1) + " of " + data.rows.length;
    box.appendChild(h);
    const table = document.createElement("table");
    Object.keys(row).forEach(function (k) {
      const tr = table.insertRow();
      const th = document.createElement("th");
      th.textContent = k; tr.appendChild(th);
      const v = row[k];
      tr.insertCell().textContent = typeof v === "number" ? PV.fmt(v) : JSON.stringify(v);
    });
    box.appendChild(table);
  }
  PV.zoomable(svg, function () { return ax; }, home, draw, false);
  home();
  draw();
  window.pursuitViewer = { ready: true, state: function () { return { chosen: chosen }; } };
})();
