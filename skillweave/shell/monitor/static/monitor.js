// The skillweave monitor page. Everything it shows is folded from the messages the server
// streams (events, behaviour structures, the map), so a live run and a replayed log are
// drawn by the same code: the replay folds the events up to the slider's time.
"use strict";

const SVG = "http://www.w3.org/2000/svg";
const RUNGS = {"state.retry": 1, "state.recovery": 2, "executor.retry": 3, "executor.alternative": 3,
               "executor.replan": 3, "option.failed": 4};
const RUNG_NAMES = {1: "state retry", 2: "recovery branch", 3: "executor (retry, alternative, re-plan)",
                    4: "team re-auction"};
const AUTONOMY = ["off", "low", "high", "full"];
const KIND_GROUPS = ["behavior", "state", "operator", "executor", "option", "auction", "progress",
                     "knowledge", "world", "log", "run", "task", "labels", "iteration"];
const PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                 "#7f7f7f", "#bcbd22", "#17becf"];
const LOG_ROWS = 150;

const messages = [];        // everything received, in order (a replay folds a prefix of it)
const structures = {};      // behaviour name -> structure (sent once per behaviour)
let mapInfo = null;
let mode = "live";
let scenario = "";
let view = freshView();
let replayTime = 0, playing = null;
let dirty = new Set(["all"]);
let commandId = 0;
const stats = {received: 0, stateChanges: 0, latencies: []};
window.monitorStats = stats;

function freshView() {
  return {time: 0, robots: {}, order: [], patterns: [], changedPatterns: {}, iterations: new Map(),
          auctions: [], recoveries: [], rungCounts: {1: 0, 2: 0, 3: 0, 4: 0}, bars: {}, knowledge: {},
          truth: {}, log: [], ended: false};
}

function robot(v, name) {
  let r = v.robots[name];
  if (!r) {
    r = v.robots[name] = {name, behavior: "", root: "", active: new Set(), outcomes: {}, taken: {},
                          feedback: {}, requests: {}, skill: "", action: "", option: "", optionStatus: "",
                          optionStart: 0, expected: null, bids: {}, autonomy: 3, paused: false, pose: null,
                          trail: [], rung: null, finished: ""};
    v.order.push(name);
    v.order.sort();
  }
  return r;
}

// -- folding events into the view -------------------------------------------------------

function fold(v, m) {
  if (m.kind === undefined) return;
  const d = m.data || {}, k = m.kind;
  v.time = Math.max(v.time, m.time);
  v.log.push(m);
  const src = m.source;
  const r = src && src !== "world" ? robot(v, src) : null;
  if (r) dirty.add(src);
  if (k === "run.poses") {
    for (const [name, p] of Object.entries(d.poses || {})) {
      const q = robot(v, name);
      q.pose = p;
      q.trail.push(p);
      if (q.trail.length > 400) q.trail.shift();
    }
    dirty.add("map");
  } else if (k === "behavior.started") {
    r.behavior = d.behavior; r.root = m.path; r.active = new Set([m.path]);
    r.outcomes = {}; r.taken = {}; r.requests = {}; r.feedback = {}; r.finished = "";
    (v.bars[src] = v.bars[src] || []).push([m.time, null, d.behavior]);
  } else if (k === "behavior.finished") {
    r.active = new Set(); r.requests = {}; r.finished = d.outcome;
    const bars = v.bars[src] || [];
    if (bars.length && bars[bars.length - 1][1] === null) bars[bars.length - 1][1] = m.time;
  } else if (k === "state.entered") {
    r.active.add(m.path);
    const parent = m.path.slice(0, m.path.lastIndexOf("/"));
    const from = r.lastExit && r.lastExit.parent === parent ? r.lastExit : null;
    if (from) r.taken[parent] = [from.name, from.outcome, m.path.slice(parent.length + 1)];
    if (src) stats.stateChanges += 1;
  } else if (k === "state.exited") {
    r.active.delete(m.path);
    const cut = m.path.lastIndexOf("/");
    r.outcomes[m.path] = d.outcome;
    r.lastExit = {parent: m.path.slice(0, cut), name: m.path.slice(cut + 1), outcome: d.outcome};
    r.taken[r.lastExit.parent] = [r.lastExit.name, d.outcome, null];
    delete r.requests[m.path]; delete r.feedback[m.path];
  } else if (k === "state.feedback") {
    r.feedback[m.path] = d.message;
  } else if (k === "operator.request") {
    r.requests[m.path] = d;
    dirty.add("map");
  } else if (k === "operator.command") {
    dirty.add("map");
    if (r && d.ok) {
      if (d.command === "autonomy") r.autonomy = typeof d.level === "number" ? d.level : AUTONOMY.indexOf(d.level);
      if (d.command === "pause") r.paused = true;
      if (d.command === "resume") r.paused = false;
      if (d.command === "approve" || d.command === "deny") delete r.requests[d.path];
    }
  } else if (k === "executor.action") {
    r.skill = d.skill; r.action = d.action;
  } else if (k === "option.started") {
    r.option = m.words || d.option; r.optionStatus = "running"; r.optionStart = m.time;
    r.expected = r.bids[d.option] !== undefined ? r.bids[d.option] : null;
  } else if (k === "option.finished") {
    r.optionStatus = d.status;
  } else if (k === "auction.bid") {
    r.bids[d.option] = d.expected_duration;
    let a = v.auctions[v.auctions.length - 1];
    if (!a || (d.round === 1 && (a.awards.length || a.bids.some(b => b.robot === src && b.round === 1)))) {
      a = {time: m.time, bids: [], awards: []};
      v.auctions.push(a);
      if (v.auctions.length > 40) v.auctions.shift();
    }
    a.bids.push({robot: src, round: d.round, words: m.words, value: d.value, expected: d.expected_duration});
    dirty.add("auctions");
  } else if (k === "auction.award") {
    const a = v.auctions[v.auctions.length - 1];
    if (a) a.awards.push({robot: d.winner, round: d.round, words: m.words, value: d.value});
    dirty.add("auctions");
  } else if (k === "progress.changed") {
    const before = Object.fromEntries(v.patterns);
    v.patterns = m.patterns || [];
    for (const [name, state] of v.patterns) if (before[name] !== state) v.changedPatterns[name] = m.time;
    dirty.add("task");
  } else if (k === "iteration.completed") {
    if (!v.iterations.has(d.iteration)) v.iterations.set(d.iteration, m.time);
    dirty.add("task");
  } else if (k === "labels.changed") {
    const at = (d.labels || []).find(l => l.startsWith("at_"));
    if (at) r.home = at.slice(3);
    dirty.add("map");
  } else if (k === "knowledge.observed") {
    v.knowledge[d.variable] = d.value;
    dirty.add("stations");
  } else if (k === "world.product_ready") {
    v.truth[d.station] = "product ready"; dirty.add("stations");
  } else if (k === "world.product_taken") {
    delete v.truth[d.station]; dirty.add("stations");
  } else if (k === "world.need") {
    v.truth[d.station] = "needs " + d.supply; dirty.add("stations");
  } else if (k === "world.need_met") {
    delete v.truth[d.station]; dirty.add("stations");
  }
  if (RUNGS[k]) {
    const rung = RUNGS[k];
    v.rungCounts[rung] += 1;
    v.recoveries.push({time: m.time, robot: src, rung, kind: k, path: m.path, data: d});
    if (r) r.rung = {rung, time: m.time, text: RUNG_NAMES[rung] + (m.path ? " at " + m.path : "")};
    dirty.add("recovery");
  }
  dirty.add("log"); dirty.add("timeline");
}

function receive(m, sent) {
  // an event is its log line (with "words" or "patterns" where the page needs them);
  // every other message has a type "t"
  stats.received += 1;
  messages.push(m);
  if (m.t === "hello") {
    mode = m.mode; scenario = m.scenario || "";
    for (const name of m.robots || []) robot(view, name);
    setupMode();
  } else if (m.t === "map") {
    mapInfo = m; dirty.add("map-base");
  } else if (m.t === "structure") {
    structures[m.behavior] = m;
  } else if (m.t === "reply") {
    if (!m.ok) toast(m.error);
  } else if (m.t === "end") {
    view.ended = true;
  } else if (m.kind !== undefined) {
    if (m.kind === "state.entered" && mode === "live") stats.latencies.push(Date.now() / 1000 - sent);
    if (mode === "live") fold(view, m);
    else lastTime = Math.max(lastTime, m.time);
  }
}
let lastTime = 0;

// -- replay ------------------------------------------------------------------------------

function setupMode() {
  document.getElementById("mode").textContent = mode === "live" ? "live run" : "replay of a saved log";
  document.getElementById("scenario").textContent = scenario;
  document.getElementById("replay").hidden = mode !== "replay";
  document.getElementById("operator-box").hidden = mode !== "live";
}

function replayTo(t) {
  replayTime = t;
  const names = view.order.slice();
  view = freshView();
  for (const name of names) robot(view, name);
  for (const m of messages) {
    if (m.kind !== undefined) {
      if (m.time > t) break;
      fold(view, m);
    }
  }
  view.time = t;
  dirty.add("all");
  schedule();
}

function setupReplay() {
  const slider = document.getElementById("slider");
  slider.addEventListener("input", () => replayTo(parseFloat(slider.value)));
  document.getElementById("play").addEventListener("click", () => {
    if (playing) { clearInterval(playing); playing = null; return; }
    playing = setInterval(() => {
      const next = Math.min(lastTime, replayTime + 2);
      slider.value = next; replayTo(next);
      if (next >= lastTime) { clearInterval(playing); playing = null; }
    }, 100);
  });
}

// -- commands ----------------------------------------------------------------------------

let socket = null;
function send(command) {
  command.id = ++commandId;
  command.operator = document.getElementById("operator").value || "";
  if (!socket || socket.readyState !== 1) { toast("not connected to the run"); return; }
  socket.send(JSON.stringify(command));
}

function toast(text) {
  const el = document.getElementById("toast");
  el.textContent = text; el.hidden = false;
  clearTimeout(toast.timer);
  toast.timer = setTimeout(() => { el.hidden = true; }, 4000);
}

// -- drawing helpers ---------------------------------------------------------------------

function el(tag, attrs, parent, text) {
  const e = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  if (parent) parent.appendChild(e);
  return e;
}
function html(tag, attrs, parent, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  if (parent) parent.appendChild(e);
  return e;
}
function setText(e, text) {
  // unchanged text is not set again: setting it would lay out and paint the element anew
  if (e.textContent !== text) e.textContent = text;
}
function clock(t) { t = Math.max(0, t); return Math.floor(t / 60) + ":" + String(Math.floor(t % 60)).padStart(2, "0"); }
function colour(name, order) { const i = order.indexOf(name); return PALETTE[(i < 0 ? 0 : i) % PALETTE.length]; }
const behaviourColours = {};
function behaviourColour(name) {
  // in the order behaviours first ran, so that no two of the first ten share a colour
  if (!(name in behaviourColours)) behaviourColours[name] = PALETTE[Object.keys(behaviourColours).length % PALETTE.length];
  return behaviourColours[name];
}

// -- the map -------------------------------------------------------------------------------

function drawMapBase() {
  const svg = document.getElementById("map");
  svg.innerHTML = "";
  if (!mapInfo) return;
  const [ox, oy] = mapInfo.origin, w = mapInfo.width, h = mapInfo.height;
  svg.setAttribute("viewBox", `${ox} ${-(oy + h)} ${w} ${h}`);
  const canvas = document.createElement("canvas");
  const rows = mapInfo.rows, cols = rows.length ? rows[0].length : 0;
  canvas.width = cols; canvas.height = rows.length;
  const ctx = canvas.getContext("2d");
  ctx.fillStyle = "#fbfcfd"; ctx.fillRect(0, 0, cols, rows.length);
  ctx.fillStyle = "#3b4a5a";
  rows.forEach((row, i) => { for (let j = 0; j < row.length; j++) if (row[j] === "1") ctx.fillRect(j, rows.length - 1 - i, 1, 1); });
  el("image", {href: canvas.toDataURL(), x: ox, y: -(oy + rows.length * mapInfo.cell), width: cols * mapInfo.cell,
               height: rows.length * mapInfo.cell, preserveAspectRatio: "none", style: "image-rendering: pixelated"}, svg);
  el("g", {id: "map-regions"}, svg);
  el("g", {id: "map-trails"}, svg);
  el("g", {id: "map-robots"}, svg);
}

function stationNotes(name) {
  const notes = [];
  for (const [variable, value] of Object.entries(view.knowledge)) {
    if (variable.split("_").includes(name)) notes.push(`${variable} = ${value}`);
  }
  return notes;
}

function drawStations() {
  if (!mapInfo) return;
  const regions = document.getElementById("map-regions");
  regions.innerHTML = "";
  for (const reg of mapInfo.regions) {
    const g = el("g", {class: "region", "data-region": reg.name}, regions);
    const [cx, cy] = reg.center, [sx, sy] = reg.size;
    el("rect", {x: cx - sx / 2, y: -(cy + sy / 2), width: sx, height: sy, rx: 0.1}, g);
    el("text", {x: cx - sx / 2 + 0.08, y: -(cy + sy / 2) + 0.45}, g, reg.name);
    stationNotes(reg.name).forEach((note, i) =>
      el("text", {class: "known", x: cx - sx / 2 + 0.08, y: -(cy + sy / 2) + 0.8 + i * 0.34}, g, note));
    if (view.truth[reg.name]) {
      el("rect", {class: "truth", x: cx + sx / 2 - 0.35, y: -(cy + sy / 2) + 0.1, width: 0.25, height: 0.25}, g)
        .appendChild(el("title", {}, null, view.truth[reg.name]));
    }
  }
}

function setAttrs(e, attrs) {
  for (const [k, v] of Object.entries(attrs)) if (e.getAttribute(k) !== String(v)) e.setAttribute(k, v);
}

function drawMap() {
  // each robot's marker and trail are made once and then only changed, so a frame paints
  // what moved rather than the whole map
  if (!mapInfo) return;
  const trails = document.getElementById("map-trails"), robots = document.getElementById("map-robots");
  for (const name of view.order) {
    const r = view.robots[name];
    const c = colour(name, view.order);
    let trail = trails.querySelector(`[data-robot="${name}"]`);
    if (r.trail.length > 1) {
      if (!trail) trail = el("polyline", {class: "trail", "data-robot": name}, trails);
      setAttrs(trail, {stroke: c, points: r.trail.map(p => `${p[0]},${-p[1]}`).join(" ")});
    } else if (trail) trail.remove();
    const pose = r.pose || regionOf(r);
    let g = robots.querySelector(`[data-robot="${name}"]`);
    if (!pose) { if (g) g.remove(); continue; }
    if (!g) {
      g = el("g", {"data-robot": name}, robots);
      el("circle", {r: 0.32}, g);
      el("text", {x: 0.38, y: -0.3}, g, name);
    }
    const cls = "robot" + (r.paused ? " paused" : "") + (Object.keys(r.requests).length ? " requesting" : "");
    setAttrs(g, {class: cls, "data-x": pose[0], "data-y": pose[1], transform: `translate(${pose[0]},${-pose[1]})`});
    setAttrs(g.firstChild, {fill: c});
  }
}

function regionOf(r) {
  // a robot that does not drive (an arm) stands where its labels say: at_<region>
  if (!mapInfo) return null;
  for (const reg of mapInfo.regions) if (r.home === reg.name) return reg.center;
  return null;
}

// -- a behaviour as a state-machine graph --------------------------------------------------

function layout(node) {
  // columns by breadth-first distance from the initial state along transitions
  const children = node.children || [];
  const names = children.map(c => c.name);
  const depth = {};
  const queue = [];
  if (node.initial && names.includes(node.initial)) { depth[node.initial] = 0; queue.push(node.initial); }
  while (queue.length) {
    const n = queue.shift();
    const c = children.find(x => x.name === n);
    const targets = Object.values(c.transitions || {}).concat(c.recovery ? [c.recovery] : []);
    for (const t of targets) if (names.includes(t) && depth[t] === undefined) { depth[t] = depth[n] + 1; queue.push(t); }
  }
  let maxDepth = 0;
  for (const n of names) { if (depth[n] === undefined) depth[n] = 0; maxDepth = Math.max(maxDepth, depth[n]); }
  const columns = [];
  for (const n of names) (columns[depth[n]] = columns[depth[n]] || []).push(n);
  const outcomes = (node.outcomes || []).filter(o => o !== "preempted");
  columns.push(outcomes.map(o => "#" + o));
  return columns;
}

function drawGraph(svg, r) {
  // the drawing is made once per behaviour (its structure does not change); a state change
  // then only sets classes and labels on it
  const s = structures[r.behavior];
  const shape = JSON.stringify([r.behavior, !!(s && s.root), r.root]);
  if (svg.dataset.shape !== shape) {
    svg.dataset.shape = shape;
    buildGraph(svg, r, s);
  }
  if (!s || !s.root) return;
  const taken = r.taken[r.root];
  for (const e of svg.querySelectorAll(".edge")) {
    const hit = !!taken && taken[0] === e.dataset.from && e.dataset.labels.split(",").includes(taken[1]);
    e.classList.toggle("taken", hit);
  }
  for (const c of s.root.children) {
    const g = svg.querySelector(`.node[data-path="${CSS.escape(r.root + "/" + c.name)}"]`);
    const path = g.dataset.path;
    const active = r.active.has(path);
    const requesting = Object.keys(r.requests).some(p => p === path || p.startsWith(path + "/"));
    const cls = "node" + (active ? " active" : "") + (requesting ? " requesting" : "") + (r.outcomes[path] ? " done" : "");
    if (g.getAttribute("class") !== cls) g.setAttribute("class", cls);
    let sub = c.type;
    if (active && c.children) {
      const inner = [...r.active].filter(p => p.startsWith(path + "/")).sort().pop();
      if (inner) sub = "› " + inner.slice(path.length + 1);
    } else if (r.outcomes[path] && !active) sub = "→ " + r.outcomes[path];
    setText(g.querySelector(".type"), sub.length > 22 ? sub.slice(0, 21) + "…" : sub);
  }
  for (const g of svg.querySelectorAll(".outcome")) g.classList.toggle("reached", r.finished === g.dataset.outcome);
}

function buildGraph(svg, r, s) {
  svg.innerHTML = "";
  if (!s || !s.root) {
    el("text", {x: 4, y: 14, class: "type"}, svg, r.behavior ? `${r.behavior} (structure unknown)` : "no behaviour running");
    svg.setAttribute("viewBox", "0 0 300 20");
    return;
  }
  const root = s.root, columns = layout(root);
  const W = 104, H = 34, GX = 38, GY = 12;
  const pos = {};
  columns.forEach((col, i) => col.forEach((n, j) => { pos[n] = [8 + i * (W + GX), 8 + j * (H + GY)]; }));
  const height = 16 + Math.max(...columns.map(c => c.length), 1) * (H + GY);
  const width = 16 + columns.length * (W + GX) - GX;
  svg.setAttribute("viewBox", `0 0 ${width} ${height}`);
  svg.style.maxHeight = Math.min(height, 220) + "px";
  el("defs", {}, svg).innerHTML = '<marker id="arrow" viewBox="0 0 8 8" refX="7" refY="4" markerWidth="6" ' +
    'markerHeight="6" orient="auto"><path d="M0,0 L8,4 L0,8 z" fill="#8a97a5"/></marker>';
  const edges = el("g", {}, svg), nodes = el("g", {}, svg);
  for (const c of root.children) {
    const targets = Object.entries(c.transitions || {}).map(([o, t]) => [o, t, false]);
    if (c.recovery) targets.push(["recovery", c.recovery, true]);
    const grouped = {};
    for (const [o, t, rec] of targets) {
      const key = pos[t] ? t : "#" + t;
      (grouped[key] = grouped[key] || {labels: [], rec}).labels.push(o);
    }
    for (const [key, g] of Object.entries(grouped)) {
      const a = pos[c.name], b = pos[key];
      if (!a || !b) continue;
      const e = el("g", {class: "edge" + (g.rec ? " recovery" : ""), "data-from": c.name,
                         "data-labels": g.labels.join(",")}, edges);
      const x1 = a[0] + W, y1 = a[1] + H / 2, x2 = b[0], y2 = b[1] + H / 2;
      let d;
      if (x2 > x1) d = `M${x1},${y1} C${x1 + GX / 2},${y1} ${x2 - GX / 2},${y2} ${x2},${y2}`;
      else d = `M${a[0] + W / 2},${a[1] + H} C${a[0] + W / 2},${a[1] + H + 26} ${b[0] + W / 2},${b[1] + H + 26} ${b[0] + W / 2},${b[1] + H}`;
      el("path", {d, "marker-end": "url(#arrow)"}, e);
      const lx = x2 > x1 ? (x1 + x2) / 2 : (a[0] + b[0]) / 2 + W / 2, ly = x2 > x1 ? (y1 + y2) / 2 - 3 : a[1] + H + 20;
      el("text", {x: lx, y: ly, "text-anchor": "middle"}, e, g.labels.join(", "));
    }
  }
  for (const c of root.children) {
    const [x, y] = pos[c.name];
    const g = el("g", {class: "node", "data-path": r.root + "/" + c.name}, nodes);
    el("rect", {x, y, width: W, height: H}, g);
    el("text", {x: x + 6, y: y + 14}, g, c.name);
    el("text", {x: x + 6, y: y + 27, class: "type"}, g, "");
  }
  for (const o of (root.outcomes || []).filter(o => o !== "preempted")) {
    const [x, y] = pos["#" + o];
    const g = el("g", {class: "outcome", "data-outcome": o}, nodes);
    el("ellipse", {cx: x + W / 2, cy: y + H / 2, rx: W / 2.6, ry: H / 2.4}, g);
    el("text", {x: x + W / 2, y: y + H / 2 + 4, "text-anchor": "middle"}, g, o);
  }
}

// -- robot cards ------------------------------------------------------------------------------

function card(name) {
  let c = document.querySelector(`.card[data-robot="${name}"]`);
  if (c) return c;
  c = html("div", {class: "card", "data-robot": name, "data-view": name}, document.getElementById("robots"));
  sight.observe(c);
  c.style.setProperty("--c", colour(name, view.order));
  c.innerHTML = `<div class="head"><span class="name"></span><span class="status"></span><span class="spacer"></span>
    <select class="autonomy" title="autonomy: transitions that need more ask the operator">${AUTONOMY.map((a, i) =>
      `<option value="${a}">${a}</option>`).join("")}</select>
    <button class="pause">pause</button><button class="preempt" title="preempt the running behaviour">preempt</button></div>
    <dl><dt>behaviour</dt><dd class="behavior"></dd><dt>active</dt><dd class="active-state"></dd>
    <dt>skill</dt><dd class="skill"></dd><dt>option</dt><dd class="option"></dd>
    <dt>remaining</dt><dd class="remaining"></dd><dt>feedback</dt><dd class="feedback"></dd></dl>
    <div class="requests"></div><div class="rung-note"></div><svg class="graph"></svg>`;
  setText(c.querySelector(".name"), name);
  c.querySelector(".autonomy").addEventListener("change", e => send({command: "autonomy", robot: name, level: e.target.value}));
  c.querySelector(".pause").addEventListener("click", () =>
    send({command: view.robots[name].paused ? "resume" : "pause", robot: name}));
  c.querySelector(".preempt").addEventListener("click", () => send({command: "preempt", robot: name}));
  return c;
}

function drawCard(name) {
  const r = view.robots[name], c = card(name);
  const live = mode === "live";
  c.querySelectorAll("button, select").forEach(b => { b.disabled = !live; });
  const status = c.querySelector(".status");
  setText(status, r.paused ? "paused" : (r.active.size ? "running" : "idle"));
  status.className = "status" + (r.paused ? " paused" : "");
  setText(c.querySelector(".pause"), r.paused ? "resume" : "pause");
  const sel = c.querySelector(".autonomy");
  if (document.activeElement !== sel) sel.value = AUTONOMY[r.autonomy] || "full";
  setText(c.querySelector(".behavior"), r.behavior ? r.behavior + (r.finished ? ` (ended: ${r.finished})` : "") : "–");
  const leaves = [...r.active].filter(p => ![...r.active].some(q => q.startsWith(p + "/")));
  setText(c.querySelector(".active-state"), leaves.join(", ") || "–");
  setText(c.querySelector(".skill"), r.skill ? `${r.skill} (${r.action})` : "–");
  setText(c.querySelector(".option"), r.option ? r.option + (r.optionStatus !== "running" ? ` [${r.optionStatus}]` : "") : "–");
  let remaining = "–";
  if (r.option && r.optionStatus === "running" && r.expected !== null) {
    const left = r.expected - (view.time - r.optionStart);
    remaining = left >= 0 ? `${left.toFixed(0)} s of ${r.expected.toFixed(0)} s expected` : `${(-left).toFixed(0)} s over the ${r.expected.toFixed(0)} s expected`;
  }
  setText(c.querySelector(".remaining"), remaining);
  const fb = leaves.map(p => r.feedback[p]).filter(Boolean);
  setText(c.querySelector(".feedback"), fb.join("; ") || "–");
  const box = c.querySelector(".requests");
  const key = JSON.stringify([mode, r.requests]);
  if (box.dataset.key !== key) drawRequests(box, name, r, key);
  const recent = r.rung && view.time - r.rung.time < 30;
  const cls = "card" + (recent ? " rung" + r.rung.rung : "");
  if (c.className !== cls) c.className = cls;
  setText(c.querySelector(".rung-note"), recent ? `rung ${r.rung.rung}: ${r.rung.text} at ${clock(r.rung.time)}` : "");
  drawGraph(c.querySelector(".graph"), r);
}

function drawRequests(box, name, r, key) {
  // redrawn only when the requests change, so a button is never replaced under the pointer
  box.dataset.key = key;
  box.innerHTML = "";
  for (const [path, q] of Object.entries(r.requests)) {
    const div = html("div", {class: "request", "data-path": path}, box);
    if (q.request === "approval") {
      html("span", {}, div, `${path.split("/").pop()} → ${q.target} (outcome ${q.outcome}) needs autonomy ${AUTONOMY[q.required]} `);
      html("button", {class: "approve"}, div, "approve").onclick = () => send({command: "approve", robot: name, path});
      html("button", {class: "deny"}, div, "deny").onclick = () => send({command: "deny", robot: name, path});
    } else {
      html("span", {}, div, `${path}: ${q.prompt} ${(q.choices || []).join(", ")}`);
    }
    div.querySelectorAll("button").forEach(b => { b.disabled = mode !== "live"; });
  }
}

// -- task, auctions, recovery, timeline, log ------------------------------------------------

function drawTask() {
  const t = document.getElementById("patterns");
  t.innerHTML = "<tr><th>pattern</th><th>state</th><th>since</th></tr>";
  for (const [name, state] of view.patterns) {
    const since = view.changedPatterns[name];
    const tr = html("tr", {class: since !== undefined && view.time - since < 5 ? "changed" : ""}, t);
    html("td", {}, tr, name); html("td", {class: "state"}, tr, state);
    html("td", {}, tr, since !== undefined ? clock(since) : "");
  }
  const n = view.iterations.size;
  setText(document.getElementById("iterations"), `${n} iteration${n === 1 ? "" : "s"} completed`);
}

function drawAuctions() {
  // newest first; an auction whose bids did not change keeps its table (only the newest
  // one grows), so a frame lays out what is new
  const box = document.getElementById("auctions");
  const want = view.auctions.slice(-6).reverse();
  const keep = new Set(want);
  for (const div of [...box.children]) if (!keep.has(div.auction)) div.remove();
  let next = box.firstChild;
  for (const a of want) {
    const n = a.bids.length + a.awards.length;
    const old = a.div && a.div.parentNode === box ? a.div : null;
    if (old && old.n === n) { next = old.nextSibling; continue; }
    const div = auctionTable(a);
    div.auction = a; div.n = n; a.div = div;
    if (old) box.replaceChild(div, old); else box.insertBefore(div, next);
    next = div.nextSibling;
  }
}

function auctionTable(a) {
  const div = html("div", {class: "auction"});
  html("div", {class: "when"}, div, `auction at ${clock(a.time)}: ${a.bids.length} bids, ${a.awards.length} awards`);
  const t = html("table", {}, div);
  t.innerHTML = "<tr><th>round</th><th>robot</th><th>option</th><th>value</th><th>expected</th></tr>";
  for (const b of a.bids) {
    const win = a.awards.some(w => w.robot === b.robot && w.round === b.round);
    const tr = html("tr", {}, t);
    html("td", {}, tr, b.round); html("td", {class: win ? "win" : ""}, tr, b.robot + (win ? " ✔" : ""));
    html("td", {}, tr, b.words || ""); html("td", {}, tr, b.value !== undefined ? b.value.toFixed(1) : "");
    html("td", {}, tr, b.expected !== undefined ? b.expected.toFixed(1) + " s" : "");
  }
  return div;
}

function drawRecovery() {
  const counts = document.getElementById("rung-counts");
  counts.innerHTML = "";
  for (const rung of [1, 2, 3, 4]) html("span", {class: "rung r" + rung}, counts, `rung ${rung} · ${RUNG_NAMES[rung]}: ${view.rungCounts[rung]}`);
  const list = document.getElementById("recoveries");
  list.innerHTML = "";
  for (const x of view.recoveries.slice(-40).reverse()) {
    const li = html("li", {}, list);
    html("span", {class: "rung r" + x.rung}, li, String(x.rung));
    const what = x.data.outcome ? ` after ${x.data.outcome}` : (x.data.reason ? `: ${x.data.reason}` : "");
    li.appendChild(document.createTextNode(` ${clock(x.time)} ${x.robot} ${x.kind}${x.path ? " " + x.path : ""}${what}`));
  }
}

function drawTimeline() {
  const svg = document.getElementById("timeline");
  svg.innerHTML = "";
  const names = view.order.filter(n => (view.bars[n] || []).length || view.robots[n]);
  const row = 22, left = 60, width = Math.max(600, svg.clientWidth || 900), top = 22;
  const end = Math.max(view.time, 1);
  const height = top + names.length * row + 22;
  svg.setAttribute("viewBox", `0 0 ${width} ${height}`);
  svg.style.height = height + "px";
  const x = t => left + (width - left - 10) * t / end;
  names.forEach((name, i) => {
    el("text", {x: 4, y: top + i * row + 15}, svg, name);
    for (const [s, e, b] of view.bars[name] || []) {
      const rect = el("rect", {x: x(s), y: top + i * row + 3, width: Math.max(1, x(e === null ? view.time : e) - x(s)),
                               height: row - 6, fill: behaviourColour(b), rx: 2}, svg);
      el("title", {}, rect, `${b} ${clock(s)}–${e === null ? "now" : clock(e)}`);
    }
  });
  for (const t of view.iterations.values()) el("line", {class: "iteration", x1: x(t), x2: x(t), y1: top, y2: top + names.length * row}, svg);
  const axis = el("g", {class: "axis"}, svg);
  const step = end > 1200 ? 300 : end > 300 ? 60 : end > 60 ? 15 : 5;
  for (let t = 0; t <= end; t += step) el("text", {x: x(t), y: height - 6, "text-anchor": "middle"}, axis, clock(t));
  const legend = [...new Set(Object.values(view.bars).flat().map(b => b[2]))];
  legend.forEach((b, i) => {
    el("rect", {x: left + i * 130, y: 4, width: 10, height: 10, fill: behaviourColour(b)}, svg);
    el("text", {x: left + i * 130 + 14, y: 13}, svg, b);
  });
}

function setupLog() {
  const kinds = document.getElementById("log-kinds");
  for (const g of KIND_GROUPS) {
    const label = html("label", {}, kinds);
    const box = html("input", {type: "checkbox", value: g}, label);
    box.checked = !["task", "labels", "run"].includes(g);
    label.appendChild(document.createTextNode(g));
    box.addEventListener("change", () => { dirty.add("log"); schedule(); });
  }
  document.getElementById("log-text").addEventListener("input", () => { dirty.add("log"); schedule(); });
  document.getElementById("log-robot").addEventListener("change", () => { dirty.add("log"); schedule(); });
}

let logDrawn = {key: null, view: null, upto: 0};
function drawLog() {
  // newest first, at most LOG_ROWS: rows already drawn stay, new ones go on top, so a frame
  // lays out only the events since the last one (all of it when a filter or the replay's
  // time changes)
  const shown = new Set([...document.querySelectorAll("#log-kinds input:checked")].map(b => b.value));
  const who = document.getElementById("log-robot").value, text = document.getElementById("log-text").value.toLowerCase();
  const select = document.getElementById("log-robot");
  if (select.options.length - 1 !== view.order.length) {
    select.innerHTML = '<option value="">all robots</option>' + view.order.map(n => `<option>${n}</option>`).join("");
    select.value = who;
  }
  const key = JSON.stringify([[...shown], who, text]);
  const fresh = logDrawn.key !== key || logDrawn.view !== view;
  const rows = html("tbody");
  for (let i = view.log.length - 1; i >= (fresh ? 0 : logDrawn.upto) && rows.rows.length < LOG_ROWS; i--) {
    const m = view.log[i];
    if (!shown.has(m.kind.split(".")[0])) continue;
    if (who && m.source !== who) continue;
    const data = JSON.stringify(m.data);
    if (text && !`${m.kind} ${m.source} ${m.path} ${data}`.toLowerCase().includes(text)) continue;
    const tr = html("tr", {class: "k-" + m.kind.split(".")[0] + " " + (m.data.level || "")}, rows);
    html("td", {}, tr, clock(m.time) + "." + String(Math.floor((m.time % 1) * 10)));
    html("td", {}, tr, m.kind); html("td", {}, tr, m.source); html("td", {}, tr, m.path);
    html("td", {}, tr, data.slice(0, 200));
  }
  const t = document.getElementById("log");
  if (fresh) t.innerHTML = "";
  if (rows.rows.length) t.insertBefore(rows, t.firstChild);
  let extra = t.rows.length - LOG_ROWS;
  for (let b = t.tBodies.length - 1; extra > 0 && b >= 0; b--) {
    const body = t.tBodies[b];
    if (body.rows.length <= extra) { extra -= body.rows.length; body.remove(); }
    else while (extra > 0) { body.deleteRow(-1); extra--; }
  }
  logDrawn = {key, view, upto: view.log.length};
}

// -- the render loop --------------------------------------------------------------------------

let lastSlow = 0, lastFast = 0, scheduled = false;
function schedule() {
  // draw on demand: the map and the robots' cards at most five times a second, the other
  // panels once a second. A run at full speed sends far more events than anyone can
  // read, and the browser's time is the run's; nothing is drawn while nothing changes.
  if (scheduled || !dirty.size) return;
  scheduled = true;
  setTimeout(() => requestAnimationFrame(render), Math.max(0, 200 - (performance.now() - lastFast)));
}

const SLOW = ["stations", "task", "auctions", "recovery", "log", "timeline"];

// What is out of view (a panel scrolled away, a card below the robots list's fold) is not
// drawn until it comes into view: at full speed the log alone would be rebuilt every second.
const outOfView = new Set(), missed = new Map();   // what was not drawn -> where it is
const sight = new IntersectionObserver(entries => {
  for (const e of entries) {
    const where = e.target.dataset.view;
    if (!e.isIntersecting) { outOfView.add(where); continue; }
    outOfView.delete(where);
    for (const [key, at] of missed) if (at === where) { missed.delete(key); dirty.add(key); schedule(); }
  }
});
for (const [id, key] of [["map-panel", "map"], ["task-panel", "task"], ["auction-panel", "auctions"],
                         ["recovery-panel", "recovery"], ["timeline-panel", "timeline"], ["log-panel", "log"]]) {
  document.getElementById(id).dataset.view = key;
  sight.observe(document.getElementById(id));
}

function due(key, all, where = key) {
  // draw ``key`` (shown in ``where``) now? A replay's jump redraws everything, seen or not.
  if (all) return true;
  if (!dirty.has(key)) return false;
  if (!outOfView.has(where)) return true;
  missed.set(key, where);
  return false;
}

let lastBeat = 0;
function beat(now) {
  document.body.classList.toggle("beat");
  lastBeat = now;
}

function render() {
  scheduled = false;
  const now = performance.now();
  lastFast = now;
  if (now - lastBeat >= 600) beat(now);
  const all = dirty.has("all");
  setText(document.getElementById("clock"), "t = " + clock(mode === "live" ? view.time : replayTime));
  if (mode === "replay") {
    const slider = document.getElementById("slider");
    if (parseFloat(slider.max) !== lastTime) slider.max = lastTime;
  }
  if (all || dirty.has("map-base")) { drawMapBase(); drawStations(); dirty.add("map"); }
  if (due("map", all)) drawMap();
  const cards = document.getElementById("robots");
  for (const name of view.order) {
    if (due(name, all) || !cards.querySelector(`.card[data-robot="${name}"]`)) drawCard(name);
  }
  const slow = all || now - lastSlow > 1000;
  if (slow) {
    if (due("stations", all, "map")) drawStations();
    if (due("task", all)) drawTask();
    if (due("auctions", all)) drawAuctions();
    if (due("recovery", all)) drawRecovery();
    if (due("log", all)) drawLog();
    if (due("timeline", all)) drawTimeline();
    lastSlow = now;
  }
  dirty = slow ? new Set() : new Set(SLOW.filter(k => dirty.has(k)));
  schedule();
}

function connect() {
  const token = new URLSearchParams(location.search).get("token");
  const url = (location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws" + (token ? "?token=" + encodeURIComponent(token) : "");
  const status = document.getElementById("connection");
  socket = new WebSocket(url);
  socket.onopen = () => { status.textContent = "connected"; status.className = "up"; };
  socket.onclose = () => { status.textContent = mode === "replay" ? "log loaded" : "run ended or disconnected"; status.className = mode === "replay" ? "up" : ""; };
  socket.onmessage = e => {
    // frames of messages; "w" is when the frame's first message was sent (wall time)
    for (const frame of JSON.parse(e.data)) for (const m of frame.m) receive(m, frame.w);
    if (mode === "replay" && replayTime === 0 && lastTime > 0 && !replayTo.done) {
      replayTo.done = true;
      document.getElementById("slider").value = lastTime;
      replayTo(lastTime);
    }
    schedule();
  };
}

setupLog();
setupReplay();
// the heartbeat of the active states: a class toggled every 600 ms, not a CSS animation
// (which would repaint every frame); while the page draws anyway, in a frame it draws
setInterval(() => { if (performance.now() - lastBeat > 700) beat(performance.now()); }, 600);
connect();
schedule();
