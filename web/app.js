// The designer page: pick a problem, edit it, watch it re-design.
// Every edit sends the whole problem (problem file schema) to POST
// /api/design, warm-started from the last solution (the shape is the last
// solution's spline, "initial": "shape"), so the problem JSON downloaded is
// exactly what produced the shape shown.

import { el, clear, frame, line, path, handles } from "/plots.js";

const TOKEN = new URLSearchParams(location.search).get("token") || "";
const CLIENT = Array.from(crypto.getRandomValues(new Uint8Array(12)), (b) => b.toString(16).padStart(2, "0")).join("");
const $ = (id) => document.getElementById(id);

// A blank start: a slightly eccentric closed wheel on recover_ks2's platform
// rig (a circle has no torque to roll with), and a plain target, x = 0.4 t².
function blank(problems) {
  const p = structuredClone(problems["bench_recover_ks2.json"]);
  p.name = "blank closed wheel";
  p.design.targets = [{ channel: "x", formula: "0.4*t^2", times: { from: 0.02, to: 0.8, step: 0.02 } }];
  return p;
}

// Loads the page cannot send (the API reads no file): what replaces them.
const PRESET_NOTES = {
  blank: "A blank start: recover_ks2's platform rig and start shape with the target x = 0.4 t²; edit the load, the constraints, the target.",
  "board_back_design.json": "The board wheel's Wii-board recording (a CSV file) is replaced by the paper's design load, a constant 800 N; drop the CSV on the load control to use the recording.",
};

const state = {
  problems: {},
  problem: null,      // the problem being edited
  result: null,       // the last design's response
  sentBody: null,     // the body that produced `result`
  before: null,       // the outline before the last design
  inflight: null,     // the newest design's request: { body, editTime, fromDrop, … }
  pending: null,      // an edit waiting for the in-flight design (while dragging)
  dragging: false,    // a target point is held
  renders: 0,
  latencies: [],      // edit → final redrawn shape, ms (drops only)
  firstLatencies: [], // edit → first redrawn outline (the first iterate's, or the final), ms
  solveTimes: [],     // server-side solve time, ms, beside them
  edits: [],          // per drop: the server's timing, the iterations, the page's drawing time
  cancelled: 0,       // designs superseded by a newer edit
};
window.kinshape = state;

// Edits counted, sent with each design: the server lets a newer edit
// supersede an older one, whatever order their requests arrive in.
let editCount = 0;

function headers(extra = {}) {
  return { "Content-Type": "application/json", "X-Kinshape-Token": TOKEN, "X-Kinshape-Client": CLIENT, ...extra };
}

// ---- controls ------------------------------------------------------------

const num = (v) => (v === "" || v === null ? null : Number(v));
const mm = (m) => (m === undefined || m === null ? "" : +(m * 1000).toPrecision(6));

function seriesTarget(t) {
  return t.samples || t.formula || t.simulate || t.csv;
}

function firstSeries(problem) {
  return problem.design.targets.findIndex(seriesTarget);
}

function fillControls(p) {
  const c = p.design.constraints || {};
  $("rig-kind").textContent = p.setup.kind;
  $("model-kind").textContent = p.model || "exact";
  $("fv").value = typeof p.setup.fv === "object" ? JSON.stringify(p.setup.fv) : p.setup.fv;
  $("thickness").value = p.plate.thickness ? mm(p.plate.thickness) : "";
  $("thickness").disabled = !p.plate.thickness;
  $("theta0").value = p.start.theta;
  $("duration").value = p.duration;
  $("r_min").value = mm(c.r_min);
  $("r_max").value = mm(c.r_max);
  $("convex").checked = c.convex !== false;
  $("tool").value = mm(c.min_curvature_radius);
  $("max_mass").value = c.max_mass ?? "";
  $("knots").value = p.design.knots;
  $("max_iterations").value = (p.design.solver || {}).max_iterations ?? 60;
  const k = firstSeries(p);
  $("channel").value = k >= 0 ? p.design.targets[k].channel || "x" : "x";
  $("target-formula").value = k >= 0 && p.design.targets[k].formula ? p.design.targets[k].formula : "";
}

function optional(obj, key, value) {
  if (value === null || Number.isNaN(value)) delete obj[key];
  else obj[key] = value;
}

function readControls() {
  const p = state.problem;
  const fv = $("fv").value.trim();
  if (fv.startsWith("{")) {
    try { p.setup.fv = JSON.parse(fv); } catch { p.setup.fv = fv; }
  } else {
    p.setup.fv = fv !== "" && Number.isFinite(Number(fv)) ? Number(fv) : fv;
  }
  if (p.plate.thickness) p.plate.thickness = num($("thickness").value) / 1000;
  p.start.theta = num($("theta0").value);
  p.duration = num($("duration").value);
  const c = (p.design.constraints ||= {});
  const m = (id) => (num($(id).value) === null ? null : num($(id).value) / 1000);
  optional(c, "r_min", m("r_min"));
  optional(c, "r_max", m("r_max"));
  c.convex = $("convex").checked;
  optional(c, "min_curvature_radius", m("tool"));
  optional(c, "max_mass", num($("max_mass").value));
  p.design.knots = num($("knots").value);
  (p.design.solver ||= {}).max_iterations = num($("max_iterations").value);
}

// ---- errors --------------------------------------------------------------

function clearErrors() {
  $("error").textContent = "";
  for (const o of document.querySelectorAll(".field-error")) o.textContent = "";
  for (const c of document.querySelectorAll(".ctl.bad")) c.classList.remove("bad");
}

// The control whose field is the longest prefix of `field`.
function controlFor(field) {
  let best = null;
  for (const c of document.querySelectorAll("[data-field]")) {
    const f = c.dataset.field;
    const prefix = field === f || field.startsWith(f + ".") || field.startsWith(f + "[");
    if (prefix && (!best || f.length > best.dataset.field.length)) best = c;
  }
  return best;
}

function showError(body, status) {
  const text = body && body.error ? body.error : `HTTP ${status}`;
  const control = body && body.field ? controlFor(body.field) : null;
  if (control) {
    control.classList.add("bad");
    const out = control.matches("output") ? control : control.querySelector(".field-error");
    out.textContent = text;
  } else {
    $("error").textContent = text;
  }
  $("status").textContent = status === 400 ? "fix the input to re-design" : `refused (HTTP ${status})`;
}

// ---- designing -------------------------------------------------------------

// A re-design after an edit explores: it stops once the objective has
// stopped improving (2 steps in a row that each lower it by less than
// 1 %) and after at most this many iterations. Both go into the problem
// sent, so the downloaded problem reproduces the shape with `kinshape design`.
const EXPLORE = { max_iterations: 8, stagnation: { steps: 2, relative_decrease: 1e-2 } };

// The body of the next design: the problem as edited, started from the last
// solution (with the exploring settings when "quick re-designs" is on).
function warmBody() {
  const p = structuredClone(state.problem);
  if (state.result) {
    p.shape = state.result.shape.definition;
    p.design.initial = "shape";
    const release = state.result.summary.release_angle;
    if (release !== undefined) p.start.theta = release;
    if ($("explore").checked) {
      const solver = (p.design.solver ||= {});
      solver.max_iterations = Math.min(solver.max_iterations ?? 60, EXPLORE.max_iterations);
      solver.stagnation = EXPLORE.stagnation;
    }
  }
  return JSON.stringify(p, null, 1);
}

function edit({ fromDrop = false, coalesce = false } = {}) {
  const editTime = performance.now();
  stopRolling();
  const body = warmBody();
  if (coalesce && state.inflight) {
    state.pending = { body, editTime, fromDrop };
    return;
  }
  design(body, editTime, fromDrop);
}

// A newer design does not abort the older one's request: the server stops
// the older at its next iteration (one design per client) and ends its
// stream, whose connection is then free for the next edit. (An aborted
// fetch closes its connection, and opening one costs ~10 ms on a busy
// machine.) The older request's late events are ignored.
async function design(body, editTime, fromDrop) {
  state.pending = null;
  const req = { body, editTime, fromDrop };
  state.inflight = req;
  clearErrors();
  $("status").textContent = "designing…";
  req.sent = performance.now() - editTime;
  try {
    const r = await fetch("/api/design", {
      method: "POST", body,
      headers: headers({ Accept: "text/event-stream", "X-Kinshape-Edit": String(++editCount) }),
    });
    if (!r.ok) {
      const error = await r.json().catch(() => null);
      if (state.inflight === req) showError(error, r.status);
      return;
    }
    await readEvents(r, req);
  } catch (e) {
    if (state.inflight === req) $("error").textContent = `the server did not answer: ${e.message}`;
  } finally {
    if (state.inflight === req) {
      state.inflight = null;
      if (state.pending) design(state.pending.body, state.pending.editTime, state.pending.fromDrop);
      else if (!rollTimer && !state.dragging && state.result) startRolling(state.result);
    }
  }
}

// For timed edits (drops), where the request's time went before the server
// answered, from the browser's resource timing (an entry comes once the
// response has ended): waiting to be written (for a connection) and
// written → the response's headers.
const awaitingTiming = [];
new PerformanceObserver((list) => {
  for (const entry of list.getEntries()) {
    const i = awaitingTiming.findIndex((r) => Math.abs(r.editTime + r.sent - entry.startTime) < 2);
    if (!entry.name.includes("/api/design") || i < 0) continue;
    const [req] = awaitingTiming.splice(i, 1);
    Object.assign(req.record, {
      connect_ms: entry.requestStart - entry.startTime,
      new_connection: entry.connectEnd > entry.connectStart,
      headers_ms: entry.responseStart - entry.requestStart,
    });
  }
  performance.clearResourceTimings();
}).observe({ type: "resource" });

async function readEvents(response, req) {
  const reader = response.body.getReader();
  const decoder = new TextDecoder();
  let buffer = "";
  let scanned = 0; // the buffer before this holds no event's end
  let max = 0;
  for (;;) {
    const { value, done } = await reader.read();
    if (done) break;
    buffer += decoder.decode(value, { stream: true });
    let cut;
    while ((cut = buffer.indexOf("\n\n", scanned)) >= 0) {
      const block = buffer.slice(0, cut);
      buffer = buffer.slice(cut + 2);
      scanned = 0;
      const event = (block.match(/^event: (.*)$/m) || [])[1];
      // A superseded design's events are not even parsed (an outline's is ~30 kB).
      if (state.inflight !== req) {
        if (event === "cancelled") state.cancelled += 1;
        continue;
      }
      const data = JSON.parse((block.match(/^data: (.*)$/m) || [])[1] || "null");
      if (event === "start") {
        max = data.max_iterations;
        req.started = performance.now() - req.editTime;
      }
      else if (event === "iteration") iterate(data, req, max);
      else if (event === "result") {
        req.arrived = performance.now() - req.editTime;
        finished(data, req);
      }
      else if (event === "error") showError(data.body, data.status);
      else if (event === "cancelled") state.cancelled += 1;
    }
    scanned = Math.max(0, buffer.length - 1);
  }
}

// An iterate's outline is not drawn when one was drawn less than this long
// ago: iterations come every few ms, each drawing takes CPU the solve needs
// on a small machine, and the next iteration or the result draws it anyway.
const OUTLINE_GAP_MS = 30;

// One iteration: its RMS, and its iterate's outline drawn while the solve
// goes on, so the shape moves as the solver does.
function iterate(data, req, max) {
  if (state.inflight !== req) return;
  $("status").textContent = `iteration ${data.iteration}/${max}`;
  $("rms").textContent = data.rms_text;
  if (!data.outline || performance.now() - (req.drawnAt ?? -Infinity) < OUTLINE_GAP_MS) return;
  req.drawnAt = performance.now();
  const swept = state.result ? state.result.summary.determined.swept : [];
  drawOutline(data.outline, state.result ? state.result.shape : null, swept);
  $("outline").dataset.iterate = data.iteration;
  if (req.firstRedraw === undefined) req.firstRedraw = performance.now() - req.editTime;
}

function finished(result, req) {
  if (state.inflight !== req) return;
  state.before = state.result ? state.result.shape : null;
  state.result = result;
  state.sentBody = req.body;
  adoptTargets(result);
  const drawing = performance.now();
  render(result);
  if (req.fromDrop) {
    const now = performance.now();
    state.latencies.push(now - req.editTime);
    state.firstLatencies.push(req.firstRedraw ?? now - req.editTime);
    state.solveTimes.push(result.summary.wall_s * 1000);
    req.record = { ...result.timing, sent_ms: req.sent, started_ms: req.started, result_ms: req.arrived,
      iterations: result.summary.iterations,
      stop: result.summary.stop, draw_ms: now - drawing, streamed_first: req.firstRedraw !== undefined };
    state.edits.push(req.record);
    awaitingTiming.push(req);
    if (awaitingTiming.length > 50) awaitingTiming.shift();
  }
}

// After a design, the series targets become samples (what a drag edits).
function adoptTargets(result) {
  const targets = state.problem.design.targets;
  let k = 0;
  targets.forEach((t, i) => {
    if (!seriesTarget(t) || k >= result.targets.length) return;
    const s = result.targets[k++];
    targets[i] = { channel: s.channel, ...(t.weight !== undefined ? { weight: t.weight } : {}),
      samples: { t: s.target.map((p) => p[0]), value: s.target.map((p) => p[1]) } };
  });
}

// ---- drawing ---------------------------------------------------------------

function render(result) {
  const s = result.summary;
  $("status").textContent = `${s.stop} after ${s.iterations} iterations, ${(s.wall_s * 1000).toFixed(0)} ms`;
  $("rms").textContent = describeRms(s.rms, s.rms_unit);
  $("summary-line").textContent = s.stop_message;
  for (const b of ["dl-dxf", "dl-svg", "dl-stl", "dl-problem"]) $(b).disabled = false;
  // A drag in progress keeps its plot (redrawing it would drop the point held).
  if (!state.dragging) drawTarget(result);
  drawResidual(result);
  drawOutline(result.shape, state.before, s.determined.swept);
  drawConstraints(s);
  if (!state.dragging) startRolling(result);
  state.renders += 1;
  $("outline").dataset.renders = state.renders;
}

function describeRms(v, unit) {
  if (unit === "m") return `${(v * 1000).toFixed(3)} mm`;
  if (unit === "m/s") return `${(v * 1000).toFixed(2)} mm/s`;
  if (unit === "m/s²") return `${(v * 1000).toFixed(2)} mm/s²`;
  if (unit === "rad") return `${(v * 1000).toFixed(2)} mrad`;
  return `${v.toExponential(3)} ${unit}`;
}

// Control points: about nine evenly spaced samples of the edited target.
function controlIndices(n) {
  const k = Math.min(9, n);
  return Array.from({ length: k }, (_, i) => Math.round((i * (n - 1)) / Math.max(1, k - 1)));
}

// Move control point `c` of `samples` to `value`, the neighbouring samples
// following linearly up to the next control points.
function dragged(values, controls, c, value) {
  const out = values.slice();
  const at = controls[c];
  const delta = value - values[at];
  const lo = c > 0 ? controls[c - 1] : at;
  const hi = c < controls.length - 1 ? controls[c + 1] : at;
  for (let i = lo; i <= hi; i++) {
    const w = i === at ? 1 : i < at ? (i - lo) / (at - lo) : (hi - i) / (hi - at);
    out[i] += delta * w;
  }
  return out;
}

function drawTarget(result) {
  const svg = $("target-plot");
  const k = firstSeries(state.problem);
  const series = result.targets[0];
  if (k < 0 || !series) { clear(svg); return; }
  const target = state.problem.design.targets[k].samples;
  $("target-label").textContent = series.label;
  const pts = (values) => target.t.map((t, i) => [t, values[i]]);
  // As built (a problem with an uncertainty section): the samples' p5–p95 band, behind the curves.
  const band = result.band && result.band.channel === series.channel ? result.band : null;
  const all = target.value.concat(series.achieved.map((p) => p[1]))
    .concat(band ? band.p5.concat(band.p95).filter(Number.isFinite) : []);
  const f = frame(svg, target.t, all, "t (s)", series.label);
  if (band) {
    const edge = band.t.map((t, i) => [t, band.p5[i]]).concat(band.t.map((t, i) => [t, band.p95[i]]).reverse());
    el("path", { d: path(edge.filter((p) => Number.isFinite(p[1])), f) + "Z", class: "band" }, svg);
  }
  $("band-label").textContent = band ? `; shaded: p5–p95 as built over ${band.samples} samples of the uncertain inputs` : "";
  line(svg, series.achieved, f, "achieved");
  const targetLine = line(svg, pts(target.value), f, "target");
  const controls = controlIndices(target.t.length);
  handles(svg, controls.map((i) => [target.t[i], target.value[i]]), f,
    () => { state.dragging = true; stopRolling(); },
    (c, v) => {
      const moved = dragged(target.value, controls, c, v);
      targetLine.setAttribute("d", path(pts(moved), f));
      state.problem.design.targets[k].samples = { t: target.t, value: moved };
      edit({ coalesce: true });
    },
    (c, v) => {
      state.dragging = false;
      state.problem.design.targets[k].samples = { t: target.t, value: dragged(target.value, controls, c, v) };
      edit({ fromDrop: true });
    });
}

function drawResidual(result) {
  const svg = $("residual-plot");
  const series = result.targets[0];
  if (!series) { clear(svg); return; }
  const r = series.achieved.map((p, i) => [p[0], p[1] - series.target[i][1]]);
  const f = frame(svg, r.map((p) => p[0]), r.map((p) => p[1]).concat([0]), "t (s)", `residual (${series.unit})`);
  line(svg, r, f, "residual");
}

function polar(samples) {
  return samples.map(([t, r]) => [r * 1000 * Math.cos(t), r * 1000 * Math.sin(t)]);
}

// About 721 samples of an outline (0.5° apart on a full turn, under 2 px
// on screen), the last kept: what is drawn (in software here, each point
// costs raster time). A shape's 1441 go to every other one; an iterate's
// outline comes with 721.
function drawn(samples) {
  const stride = Math.max(1, Math.round((samples.length - 1) / 720));
  return samples.filter((_, i) => i % stride === 0 || i === samples.length - 1);
}

// The outline `shape` (as shape.json has it) to scale, `previous` dashed
// beside it, the arcs `swept` in colour.
function drawOutline(shape, previous, swept) {
  const svg = $("outline");
  clear(svg);
  const radii = shape.samples.map(([, r]) => r * 1000);
  const rmax = Math.max(...radii, ...(previous ? previous.samples.map(([, r]) => r * 1000) : []));
  const now = polar(drawn(shape.samples));
  const before = previous ? polar(drawn(previous.samples)) : null;
  const s = 180 / rmax;
  const d = (pts, close) => pts.map(([x, y], i) => `${i ? "L" : "M"}${(200 + s * x).toFixed(1)},${(200 - s * y).toFixed(1)}`).join("") + (close ? "Z" : "");
  const closed = shape.closed;
  const edge = (pts) => (closed ? pts : [[0, 0], ...pts]);
  if (before) el("path", { class: "outline-before", d: d(edge(before), true) }, svg);
  el("path", { class: "outline-now", id: "outline-now", d: d(edge(now), true) }, svg);
  const tau = 2 * Math.PI;
  for (const w of swept) {
    const [lo, hi] = [Math.min(w.from, w.to), Math.max(w.from, w.to)];
    const inArc = (t) => {
      if (!closed) return t >= lo && t <= hi;
      const u = ((t - lo) % tau + tau) % tau;
      return hi - lo >= tau || u <= hi - lo;
    };
    const pts = drawn(shape.samples).filter(([t]) => inArc(t));
    if (pts.length > 1) el("path", { class: "swept", d: d(polar(pts), false) }, svg);
  }
  el("circle", { class: "axle", cx: 200, cy: 200, r: 3 }, svg);
  const bar = [10, 20, 50, 100, 200].find((b) => b * s > 60) || 200;
  el("line", { class: "scalebar", x1: 20, x2: 20 + bar * s, y1: 385, y2: 385 }, svg);
  el("text", { x: 20, y: 378 }, svg).textContent = `${bar} mm`;
  $("scale-note").textContent = `(R ${Math.min(...radii).toFixed(1)}–${Math.max(...radii).toFixed(1)} mm)`;
}

function drawConstraints(s) {
  const body = $("constraints").querySelector("tbody");
  body.textContent = "";
  for (const c of s.constraints) {
    const unit = c.unit === "1" ? "" : ` ${c.unit}`;
    const upper = c.name === "r_max" || c.name === "max_mass";
    const margin = upper ? c.limit - c.value : c.value - c.limit;
    const row = body.insertRow();
    const cells = [
      `${c.quantity}${c.at_theta !== undefined ? ` (θ = ${c.at_theta.toFixed(2)} rad)` : ""}`,
      `${fmt(c.value)}${unit}`, `${fmt(c.limit)}${unit}`, `${fmt(margin)}${unit}`,
      c.ok ? (c.binding ? "met, binding" : "met") : "VIOLATED",
    ];
    cells.forEach((text, i) => {
      const td = row.insertCell();
      td.textContent = text;
      if (i === 4) td.className = c.ok ? "ok" : "bad";
    });
  }
}

function fmt(v) {
  return Number.isFinite(v) ? (+v.toPrecision(4)).toString() : String(v);
}

// ---- rolling -----------------------------------------------------------------

// The rolling animation pauses while a target point is held or a design
// runs (it resumes with the result): its frames are drawn in software here
// and would take the CPU the solve and the redraw need.
let rollTimer = null;

function stopRolling() {
  if (rollTimer) cancelAnimationFrame(rollTimer);
  rollTimer = null;
}

function interp(xs, ys, x) {
  if (x <= xs[0]) return ys[0];
  if (x >= xs[xs.length - 1]) return ys[ys.length - 1];
  let lo = 0, hi = xs.length - 1;
  while (hi - lo > 1) { const m = (lo + hi) >> 1; if (xs[m] <= x) lo = m; else hi = m; }
  const w = (x - xs[lo]) / (xs[hi] - xs[lo]);
  return ys[lo] + w * (ys[hi] - ys[lo]);
}

// The shape turned so that the contact at θ is its lowest point (the
// outward normal there points down: rotation −π/2 − θ + ψ, tan ψ = R'/R),
// its axle at the travel x.
function startRolling(result) {
  stopRolling();
  const svg = $("roll");
  clear(svg);
  const samples = result.shape.samples;
  const th = samples.map((p) => p[0]);
  const psi = samples.map((p, i) => {
    const a = samples[Math.max(0, i - 1)], b = samples[Math.min(samples.length - 1, i + 1)];
    return Math.atan2((b[1] - a[1]) / (b[0] - a[0]), p[1]);
  });
  const tr = result.trajectory;
  if (!tr.t.length) return;
  const rmax = Math.max(...samples.map((p) => p[1])) * 1000;
  const travel = Math.max(...tr.x) - Math.min(...tr.x);
  const s = Math.min(260 / (2 * rmax), 520 / (travel * 1000 + 2 * rmax));
  const x0 = 280 + (s * 1000 * (Math.max(...tr.x) + Math.min(...tr.x))) / 2;
  const groundY = 285;
  el("line", { class: "ground", x1: 0, x2: 560, y1: groundY, y2: groundY }, svg);
  const body = el("path", { class: "outline-now" }, svg);
  const axle = el("circle", { class: "axle", r: 3 }, svg);
  const pts = polar(samples.filter((_, i) => i % 4 === 0));
  const closed = result.shape.closed;
  const period = tr.t[tr.t.length - 1] + 0.6;
  const t0 = performance.now();
  const tick = () => {
    const t = Math.min(((performance.now() - t0) / 1000) % period, tr.t[tr.t.length - 1]);
    let theta = interp(tr.t, tr.theta, t);
    if (closed) theta = ((theta - th[0]) % (2 * Math.PI) + 2 * Math.PI) % (2 * Math.PI) + th[0];
    const rot = -Math.PI / 2 - theta + interp(th, psi, theta);
    const [c, sn] = [Math.cos(rot), Math.sin(rot)];
    const turned = (closed ? pts : [[0, 0], ...pts]).map(([x, y]) => [x * c - y * sn, x * sn + y * c]);
    const low = Math.min(...turned.map((p) => p[1]));
    const ax = x0 - s * 1000 * interp(tr.t, tr.x, t);
    const ay = groundY + s * low;
    body.setAttribute("d", turned.map(([x, y], i) => `${i ? "L" : "M"}${(ax + s * x).toFixed(1)},${(ay - s * y).toFixed(1)}`).join("") + "Z");
    axle.setAttribute("cx", ax);
    axle.setAttribute("cy", ay);
    $("roll-time").textContent = `t = ${t.toFixed(2)} s`;
    rollTimer = requestAnimationFrame(tick);
  };
  tick();
}

// ---- inputs: presets, controls, CSV drops, downloads --------------------------

function preset(name) {
  const p = name === "blank" ? blank(state.problems) : structuredClone(state.problems[name]);
  if (name === "board_back_design.json") p.setup.fv = 800.0;
  $("note").textContent = PRESET_NOTES[name] || "";
  state.problem = p;
  state.result = null;
  state.before = null;
  fillControls(p);
  clearErrors();
  edit({});
}

function onControl() {
  readControls();
  edit({ fromDrop: true });
}

function switchChannel() {
  const k = firstSeries(state.problem);
  if (k < 0 || !state.result) return;
  const channel = $("channel").value;
  const tr = state.result.trajectory;
  const t = state.problem.design.targets[k].samples.t;
  const value = t.map((ti) => interp(tr.t, tr[channel], ti));
  state.problem.design.targets[k] = { channel, samples: { t, value } };
  edit({ fromDrop: true });
}

function applyFormula() {
  const k = firstSeries(state.problem);
  const formula = $("target-formula").value.trim();
  if (k < 0 || !formula) return;
  const old = state.problem.design.targets[k];
  const t = old.samples ? old.samples.t : null;
  const times = t ? { from: t[0], to: t[t.length - 1], step: (t[t.length - 1] - t[0]) / Math.max(1, t.length - 1) } : old.times;
  state.problem.design.targets[k] = { channel: $("channel").value, formula, times };
  edit({ fromDrop: true });
}

// Two columns of a CSV with a header row: the first (or `t`) and `column` (or the second).
function csvColumns(text, column) {
  const rows = text.trim().split(/\r?\n/).map((l) => l.split(",").map((c) => c.trim()));
  const head = rows.shift();
  const ti = Math.max(0, head.indexOf("t"));
  let vi = column ? head.indexOf(column) : -1;
  if (vi < 0) vi = ti === 0 ? 1 : 0;
  const t = [], v = [];
  rows.forEach((r, i) => {
    const [a, b] = [Number(r[ti]), Number(r[vi])];
    if (!Number.isFinite(a) || !Number.isFinite(b)) throw new Error(`line ${i + 2}: expected numbers in columns ${head[ti]} and ${head[vi]}`);
    t.push(a); v.push(b);
  });
  return { t, v, name: head[vi] };
}

// A recording as a formula: linear interpolation between its points, held
// at the ends (the same as a CSV load), at most 64 points (resampled).
function recordingFormula(t, v) {
  let [ts, vs] = [t, v];
  if (t.length > 64) {
    ts = Array.from({ length: 64 }, (_, i) => t[0] + (i * (t[t.length - 1] - t[0])) / 63);
    vs = ts.map((x) => interp(t, v, x));
  }
  const terms = [vs[0].toPrecision(6)];
  for (let i = 0; i + 1 < ts.length; i++) {
    const slope = (vs[i + 1] - vs[i]) / (ts[i + 1] - ts[i]);
    if (slope !== 0) terms.push(`${slope.toPrecision(6)}*(min(max(t,${ts[i]}),${ts[i + 1]})-${ts[i]})`);
  }
  return { formula: terms.join("+").replace(/\+-/g, "-"), resampled: t.length > 64 };
}

function droppable(target, onText) {
  target.addEventListener("dragover", (e) => { e.preventDefault(); target.classList.add("dropping"); });
  target.addEventListener("dragleave", () => target.classList.remove("dropping"));
  target.addEventListener("drop", async (e) => {
    e.preventDefault();
    target.classList.remove("dropping");
    const file = e.dataTransfer.files[0];
    if (!file) return;
    try { onText(await file.text(), file.name); } catch (err) { $("error").textContent = `${file.name}: ${err.message}`; }
  });
}

async function download(format) {
  if (!state.result) return;
  if (format === "problem") {
    save(new Blob([state.sentBody], { type: "application/json" }), "problem.json");
    return;
  }
  const thickness = state.problem.plate.thickness ? state.problem.plate.thickness * 1000 : 10;
  const body = JSON.stringify({ shape: state.result.shape.definition, format, thickness, label: state.problem.name || "kinshape designer" });
  const r = await fetch("/api/export", { method: "POST", body, headers: headers() });
  if (!r.ok) { showError(await r.json().catch(() => null), r.status); return; }
  save(await r.blob(), `kinshape.${format}`);
}

function save(blob, name) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 1000);
}

async function main() {
  if (!TOKEN) {
    $("error").textContent = "open the URL kinshape serve printed: it carries this launch's token";
  }
  state.problems = await (await fetch("/problems.json")).json();
  $("preset").addEventListener("change", (e) => preset(e.target.value));
  for (const id of ["fv", "thickness", "theta0", "duration", "r_min", "r_max", "convex", "tool", "max_mass", "knots", "max_iterations"]) {
    $(id).addEventListener("change", onControl);
  }
  $("channel").addEventListener("change", switchChannel);
  $("apply-formula").addEventListener("click", applyFormula);
  for (const f of ["dxf", "svg", "stl", "problem"]) $(`dl-${f}`).addEventListener("click", () => download(f));
  droppable($("target-plot"), (text) => {
    const k = firstSeries(state.problem);
    const { t, v } = csvColumns(text);
    if (t.length > 5000) throw new Error(`expected at most 5000 rows, got ${t.length}`);
    state.problem.design.targets[k >= 0 ? k : 0] = { channel: $("channel").value, samples: { t, value: v } };
    edit({ fromDrop: true });
  });
  droppable($("fv").closest("label"), (text, name) => {
    const { t, v, name: column } = csvColumns(text, "fv");
    const { formula, resampled } = recordingFormula(t, v);
    $("fv").value = formula;
    $("note").textContent = `load: column ${column} of ${name} as a formula interpolating ${resampled ? "64 evenly resampled" : "all"} of its ${t.length} points`;
    onControl();
  });
  preset($("preset").value);
}

main();
