// Plots drawn as SVG: axes with ticks, lines, draggable points, outlines.

const NS = "http://www.w3.org/2000/svg";

export function el(name, attrs = {}, parent = null) {
  const e = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

export function clear(svg) {
  while (svg.firstChild) svg.removeChild(svg.firstChild);
}

// About five round ticks over [lo, hi].
function ticks(lo, hi) {
  const span = hi - lo || 1;
  const step0 = Math.pow(10, Math.floor(Math.log10(span / 5)));
  const step = [1, 2, 5, 10].map((m) => m * step0).find((s) => span / s <= 6);
  const out = [];
  const decimals = Math.max(0, -Math.floor(Math.log10(step)));
  for (let k = Math.ceil(lo / step); k * step <= hi + 1e-12 * span; k++) out.push(+(k * step).toFixed(decimals));
  return out;
}

function extent(values) {
  let lo = Infinity, hi = -Infinity;
  for (const v of values) if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  if (!Number.isFinite(lo)) return [0, 1];
  if (hi - lo < 1e-12) { lo -= 0.5 * Math.abs(lo || 1); hi += 0.5 * Math.abs(hi || 1); }
  const pad = 0.06 * (hi - lo);
  return [lo - pad, hi + pad];
}

// A frame mapping data to the svg's viewBox, with axes drawn.
export function frame(svg, xs, ys, xlabel, ylabel, fixedY = null) {
  clear(svg);
  const [w, h] = [svg.viewBox.baseVal.width, svg.viewBox.baseVal.height];
  const m = { l: 58, r: 12, t: 10, b: 34 };
  const [x0, x1] = extent(xs);
  const [y0, y1] = fixedY || extent(ys);
  const sx = (x) => m.l + ((x - x0) / (x1 - x0)) * (w - m.l - m.r);
  const sy = (y) => h - m.b - ((y - y0) / (y1 - y0)) * (h - m.t - m.b);
  const inv = (py) => y0 + ((h - m.b - py) / (h - m.t - m.b)) * (y1 - y0);
  for (const t of ticks(x0, x1)) {
    el("line", { class: "grid", x1: sx(t), x2: sx(t), y1: m.t, y2: h - m.b }, svg);
    el("text", { x: sx(t), y: h - m.b + 14, "text-anchor": "middle" }, svg).textContent = t;
  }
  for (const t of ticks(y0, y1)) {
    el("line", { class: "grid", x1: m.l, x2: w - m.r, y1: sy(t), y2: sy(t) }, svg);
    el("text", { x: m.l - 4, y: sy(t) + 4, "text-anchor": "end" }, svg).textContent = t;
  }
  el("line", { class: "axis", x1: m.l, x2: m.l, y1: m.t, y2: h - m.b }, svg);
  el("line", { class: "axis", x1: m.l, x2: w - m.r, y1: h - m.b, y2: h - m.b }, svg);
  el("text", { x: (w + m.l) / 2, y: h - 4, "text-anchor": "middle" }, svg).textContent = xlabel;
  el("text", { x: 12, y: h / 2, transform: `rotate(-90 12 ${h / 2})`, "text-anchor": "middle" }, svg).textContent = ylabel;
  return { sx, sy, inv, y0, y1 };
}

export function path(points, f) {
  return points.map((p, i) => `${i ? "L" : "M"}${f.sx(p[0]).toFixed(2)},${f.sy(p[1]).toFixed(2)}`).join("");
}

export function line(svg, points, f, cls) {
  return el("path", { d: path(points, f), class: cls }, svg);
}

// Points that can be dragged up and down; onStart(i) when one is taken,
// onMove(i, value) while dragging, onDrop(i, value) on release.
export function handles(svg, points, f, onStart, onMove, onDrop) {
  points.forEach((p, i) => {
    const c = el("circle", { class: "handle", cx: f.sx(p[0]), cy: f.sy(p[1]), r: 7, "data-index": i }, svg);
    c.addEventListener("pointerdown", (ev) => {
      ev.preventDefault();
      c.setPointerCapture(ev.pointerId);
      c.classList.add("dragging");
      onStart(i);
      const ctm = () => svg.getScreenCTM().inverse();
      const valueAt = (e) => {
        const pt = svg.createSVGPoint();
        pt.x = e.clientX; pt.y = e.clientY;
        return f.inv(pt.matrixTransform(ctm()).y);
      };
      const move = (e) => {
        const v = valueAt(e);
        c.setAttribute("cy", f.sy(v));
        onMove(i, v);
      };
      const up = (e) => {
        c.removeEventListener("pointermove", move);
        c.removeEventListener("pointerup", up);
        c.classList.remove("dragging");
        onDrop(i, valueAt(e));
      };
      c.addEventListener("pointermove", move);
      c.addEventListener("pointerup", up);
    });
  });
}
