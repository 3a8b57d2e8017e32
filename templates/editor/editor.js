// orchestrate edit: the page. It keeps the spec as the object the file parses to (its keys in their
// order, `_comment` and fields it does not show kept), lets the map and the tables change it, has the
// server check it by S0 as the CLI does after each change, saves it and runs it.
"use strict";

const token = new URLSearchParams(location.search).get("token");
const NEW_SPEC = {
  locations: [{ id: "l1", coordinates: { x: 1, y: 1 } }],
  paths: [],
  tasks: [],
  agents: [],
  constraints: { mission_probability_of_success: 0.9, min_assignment_probability: 0.5 },
};
let spec = null;
let routes = null;

const $ = (id) => document.getElementById(id);

function api(path, body) {
  const init = { headers: { "x-orchestrate-token": token } };
  if (body !== undefined) {
    init.method = "POST";
    init.headers["content-type"] = "application/json";
    init.body = typeof body === "string" ? body : JSON.stringify(body);
  }
  return fetch(path, init);
}

// A spec path (["agents", 1, "tasks", 0, "cost"]) as S0 names it: agents[1].tasks[0].cost.
function place(path) {
  return path.map((p, i) => (typeof p === "number" ? `[${p}]` : (i ? "." : "") + p)).join("");
}

function get(path) {
  return path.reduce((o, k) => (o === undefined || o === null ? undefined : o[k]), spec);
}

function set(path, value) {
  const parent = get(path.slice(0, -1));
  const key = path[path.length - 1];
  if (value === undefined) delete parent[key];
  else parent[key] = value;
}

// What a number field holds: a number where the text is one, else the text as typed (S0 says why).
function parsed(text, kind) {
  const t = text.trim();
  if (kind === "text") return t;
  if (t === "") return undefined;
  return /^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/.test(t) ? Number(t) : t;
}

function element(tag, attributes = {}, children = []) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attributes)) {
    if (k === "text") e.textContent = v;
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

// An input bound to the spec at `path`: "text", "number" (empty is absent) or "required" (a number).
function field(path, kind = "number") {
  const value = get(path);
  const input = element("input", { "data-place": place(path), value: value === undefined ? "" : String(value) });
  input.addEventListener("input", () => {
    const v = parsed(input.value, kind === "text" ? "text" : "number");
    set(path, kind === "required" && v === undefined ? "" : v);
    changed(false);
  });
  // An id renamed: the lists that offer it, once the field is left (not at each key).
  if (kind === "text") input.addEventListener("change", () => renderTables());
  return input;
}

function choice(path, options, { optional = false } = {}) {
  const select = element("select", { "data-place": place(path) });
  if (optional) select.append(element("option", { value: "", text: "–" }));
  for (const o of options) select.append(element("option", { value: o, text: o }));
  select.value = get(path) ?? "";
  select.addEventListener("change", () => {
    set(path, select.value === "" && optional ? undefined : select.value);
    changed(true);
  });
  return select;
}

function button(text, action) {
  const b = element("button", { type: "button", text });
  b.addEventListener("click", () => {
    action();
    changed(true);
  });
  return b;
}

function row(cells) {
  return element("tr", {}, cells.map((c) => element("td", {}, [c])));
}

function head(names) {
  return element("tr", {}, names.map((n) => element("th", { text: n })));
}

const ids = (list) => (list || []).map((x) => x.id);

function renderTables() {
  const constraints = $("constraints");
  constraints.replaceChildren(
    head(["p_succ", "gamma", "deadline", "worst-case deadline"]),
    row([
      field(["constraints", "mission_probability_of_success"], "required"),
      field(["constraints", "min_assignment_probability"], "required"),
      field(["constraints", "deadline"]),
      field(["constraints", "worst_case_deadline"]),
    ]),
  );
  const locations = $("locations");
  locations.replaceChildren(head(["id", "x", "y", "capacity", ""]));
  spec.locations.forEach((l, i) => {
    if (!l.coordinates) l.coordinates = { x: i + 1, y: 0 };
    locations.append(
      row([
        field(["locations", i, "id"], "text"),
        field(["locations", i, "coordinates", "x"], "required"),
        field(["locations", i, "coordinates", "y"], "required"),
        field(["locations", i, "capacity"]),
        button("×", () => spec.locations.splice(i, 1)),
      ]),
    );
  });
  const where = ids(spec.locations);
  const paths = $("paths");
  paths.replaceChildren(head(["from", "to", "distance", ""]));
  spec.paths.forEach((_, i) =>
    paths.append(
      row([
        choice(["paths", i, "start_location"], where),
        choice(["paths", i, "end_location"], where),
        field(["paths", i, "distance"], "required"),
        button("×", () => spec.paths.splice(i, 1)),
      ]),
    ),
  );
  const tasks = $("tasks");
  tasks.replaceChildren(head(["type", "duration", "instance", "location", "optional", ""]));
  spec.tasks.forEach((t, i) => {
    tasks.append(row([field(["tasks", i, "id"], "text"), field(["tasks", i, "duration"]), button("+ instance", () => t.instances.push({ id: `${t.id}-${t.instances.length + 1}`, location: where[0] })), element("span"), element("span"), button("×", () => spec.tasks.splice(i, 1))]));
    t.instances.forEach((x, k) => {
      const optional = element("input", { type: "checkbox", "data-place": place(["tasks", i, "instances", k, "optional"]) });
      optional.checked = x.optional === true;
      optional.addEventListener("change", () => {
        set(["tasks", i, "instances", k, "optional"], optional.checked ? true : undefined);
        changed(false);
      });
      tasks.append(row([element("span"), element("span"), field(["tasks", i, "instances", k, "id"], "text"), choice(["tasks", i, "instances", k, "location"], where), optional, button("×", () => t.instances.splice(k, 1))]));
    });
  });
  tasks.append(row([button("+ task type", () => spec.tasks.push({ id: `type${spec.tasks.length + 1}`, instances: [] }))]));
  const agents = $("agents");
  agents.replaceChildren();
  spec.agents.forEach((a, i) => {
    const caps = element("table", {}, [head(["task type", "P[success]", "cost", "attempts", "duration", ""])]);
    a.tasks.forEach((_, k) =>
      caps.append(
        row([
          choice(["agents", i, "tasks", k, "type"], ids(spec.tasks)),
          field(["agents", i, "tasks", k, "probability_of_success"], "required"),
          field(["agents", i, "tasks", k, "cost"], "required"),
          field(["agents", i, "tasks", k, "number_of_retries"], "required"),
          field(["agents", i, "tasks", k, "duration"]),
          button("×", () => a.tasks.splice(k, 1)),
        ]),
      ),
    );
    // `type` is informative: human and robot, and whatever the spec says (the vineyard's "worker").
    const named = [...new Set([a.type, "human", "robot"].filter(Boolean))];
    const kinds = element("select", { "data-place": place(["agents", i, "type"]) }, named.map((k) => element("option", { value: k, text: k })));
    kinds.value = a.type || "robot";
    kinds.addEventListener("change", () => {
      a.type = kinds.value;
      changed(false);
    });
    const card = element("div", { class: "agent-card" }, [
      element("table", {}, [
        head(["id", "type", "start", "speed", "work limit", ""]),
        row([field(["agents", i, "id"], "text"), kinds, choice(["agents", i, "initial_location"], where), field(["agents", i, "speed"]), field(["agents", i, "max_work"]), button("×", () => spec.agents.splice(i, 1))]),
      ]),
      caps,
      button("+ capability", () => a.tasks.push({ type: ids(spec.tasks)[0] || "", probability_of_success: 0.9, cost: 1, number_of_retries: 2 })),
    ]);
    agents.append(card);
  });
  agents.append(button("+ agent", () => spec.agents.push({ id: `agent${spec.agents.length + 1}`, type: "robot", initial_location: where[0], tasks: [] })));
}

const SVG = "http://www.w3.org/2000/svg";
function svg(tag, attributes = {}, text) {
  const e = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attributes)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

// The map's scale: the coordinates' box fitted into the drawing, fixed while a location is dragged.
function scale() {
  const xs = spec.locations.map((l) => Number(l.coordinates?.x) || 0);
  const ys = spec.locations.map((l) => Number(l.coordinates?.y) || 0);
  const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  const unit = Math.min(560 / Math.max(x1 - x0, 1), 360 / Math.max(y1 - y0, 1));
  return {
    at: (c) => [40 + ((Number(c?.x) || 0) - x0) * unit, 400 - ((Number(c?.y) || 0) - y0) * unit],
    back: (px, py) => ({ x: x0 + (px - 40) / unit, y: y0 + (400 - py) / unit }),
  };
}

const COLOURS = ["#1d3557", "#e76f51", "#2a9d8f", "#8338ec", "#f4a261", "#457b9d", "#c2255c", "#6a994e"];
let dragging = null;

function renderMap() {
  const map = $("map");
  const s = dragging ? dragging.scale : scale();
  map.replaceChildren();
  const at = Object.fromEntries(spec.locations.map((l) => [l.id, s.at(l.coordinates)]));
  for (const p of spec.paths) {
    const [a, b] = [at[p.start_location], at[p.end_location]];
    if (!a || !b) continue;
    map.append(svg("line", { class: "path", x1: a[0], y1: a[1], x2: b[0], y2: b[1], stroke: "#adb5bd", "stroke-width": 2 }));
    map.append(svg("text", { x: (a[0] + b[0]) / 2 + 4, y: (a[1] + b[1]) / 2 - 4, "font-size": 11, fill: "#666" }, String(p.distance)));
  }
  (routes || []).forEach((r, k) => {
    const points = r.stops.map((id) => at[id]).filter(Boolean);
    if (points.length < 2) return;
    const offset = 3 * (k - (routes.length - 1) / 2);
    map.append(svg("polyline", { class: "route", "data-agent": r.agent, points: points.map(([x, y]) => `${x + offset},${y + offset}`).join(" "), fill: "none", stroke: COLOURS[k % COLOURS.length], "stroke-width": 3, "stroke-opacity": 0.75 }));
  });
  const here = {};
  for (const t of spec.tasks) for (const x of t.instances || []) (here[x.location] ||= []).push(x.id);
  spec.locations.forEach((l, i) => {
    const [x, y] = at[l.id];
    const g = svg("g", { class: "location", "data-id": l.id });
    g.append(svg("circle", { cx: x, cy: y, r: 9, fill: "#fff", stroke: "#1d3557", "stroke-width": 2 }));
    g.append(svg("text", { x: x + 12, y: y + 4, "font-weight": "bold" }, l.id));
    (here[l.id] || []).forEach((t, k) => g.append(svg("text", { class: "instance", x: x + 12, y: y + 18 + 12 * k, "font-size": 10, fill: "#457b9d" }, t)));
    // Drag to move; with Shift, drag to another location to draw a path to it.
    g.addEventListener("pointerdown", (e) => {
      if (e.shiftKey) linking = { from: l.id, scale: s };
      else dragging = { index: i, scale: s };
      try {
        map.setPointerCapture(e.pointerId);
      } catch {
        // A pointer the page did not see go down (a synthetic event) cannot be captured.
      }
    });
    map.append(g);
  });
  spec.agents.forEach((a, k) => {
    const start = at[a.initial_location];
    if (!start) return;
    map.append(svg("rect", { class: "agent", "data-agent": a.id, x: start[0] - 20 - 10 * k, y: start[1] - 22, width: 8, height: 8, fill: COLOURS[k % COLOURS.length] }, ""));
  });
}

let linking = null;

// A new location id: l1, l2, ... the first not taken.
function freshId() {
  const taken = new Set(ids(spec.locations));
  let k = spec.locations.length + 1;
  while (taken.has(`l${k}`)) k += 1;
  return `l${k}`;
}

function attachDrag() {
  const map = $("map");
  const at = (e) => {
    const box = map.getBoundingClientRect();
    return [e.clientX - box.left, e.clientY - box.top];
  };
  // A double click on the map's ground adds a location there.
  map.addEventListener("dblclick", (e) => {
    if (e.target !== map) return;
    const c = scale().back(...at(e));
    spec.locations.push({ id: freshId(), coordinates: { x: Math.round(c.x * 10) / 10, y: Math.round(c.y * 10) / 10 } });
    changed(true);
  });
  map.addEventListener("pointerup", (e) => {
    if (!linking) return;
    const [px, py] = at(e);
    const to = spec.locations.find((l) => {
      const [x, y] = linking.scale.at(l.coordinates);
      return Math.hypot(x - px, y - py) <= 12;
    });
    const from = linking.from;
    linking = null;
    if (!to || to.id === from) return;
    const exists = spec.paths.some((p) => [p.start_location, p.end_location].sort().join() === [from, to.id].sort().join());
    if (exists) return;
    const [a, b] = [spec.locations.find((l) => l.id === from).coordinates, to.coordinates];
    spec.paths.push({ start_location: from, end_location: to.id, distance: Math.round(Math.hypot(a.x - b.x, a.y - b.y) * 100) / 100 });
    changed(true);
  });
  map.addEventListener("pointermove", (e) => {
    if (!dragging) return;
    const box = map.getBoundingClientRect();
    const c = dragging.scale.back(e.clientX - box.left, e.clientY - box.top);
    spec.locations[dragging.index].coordinates = { x: Math.round(c.x * 10) / 10, y: Math.round(c.y * 10) / 10 };
    renderMap();
  });
  map.addEventListener("pointerup", () => {
    if (!dragging) return;
    dragging = null;
    changed(true);
  });
}

let pending = null;
// After an edit: the map again (and the tables where ids or lists changed), then S0 a moment later.
function changed(structure) {
  if (structure) renderTables();
  renderMap();
  clearTimeout(pending);
  pending = setTimeout(check, 250);
}

const text = () => JSON.stringify(spec, null, 2) + "\n";

// Undo: the spec as it stood at each pause in the editing (the check's moments), newest last.
const history = [];

function remember() {
  const now = text();
  if (history[history.length - 1] !== now) history.push(now);
  if (history.length > 200) history.shift();
}

function undo() {
  if (history.length < 2) return;
  history.pop();
  spec = JSON.parse(history[history.length - 1]);
  renderTables();
  renderMap();
  check();
}

async function check() {
  remember();
  const r = await (await api("/api/check", text())).json();
  show(r.error);
  return !r.error;
}

// An error at its field (the field whose place is the error's, else the first within it), and above.
function show(error) {
  for (const e of document.querySelectorAll(".invalid")) e.classList.remove("invalid");
  for (const e of document.querySelectorAll(".field-error")) e.remove();
  $("problem").hidden = !error;
  if (!error) return;
  $("problem").textContent = error.message;
  if (!error.place) return;
  const fields = [...document.querySelectorAll("[data-place]")];
  const target = fields.find((f) => f.dataset.place === error.place) || fields.find((f) => f.dataset.place.startsWith(error.place));
  if (!target) return;
  target.classList.add("invalid");
  target.after(element("span", { class: "field-error", text: error.message.slice(error.place.length + 2) }));
}

async function save() {
  const r = await api("/api/save", { text: text() });
  const body = await r.json();
  if (r.ok) $("status").textContent = `saved ${body.saved}`;
  else show(body);
}

async function run() {
  const r = await api("/api/run", { text: text() });
  if (!r.ok) {
    show(await r.json());
    return;
  }
  $("result").hidden = false;
  $("status").textContent = "running";
  routes = null;
  // The run's progress streamed (server-sent events): each line, then the state at its end.
  const lines = [];
  const source = new EventSource(`/api/run/events?token=${token}`);
  source.addEventListener("line", (e) => {
    lines.push(e.data);
    $("progress").textContent = lines.join("\n");
  });
  source.addEventListener("done", (e) => {
    source.close();
    finished(JSON.parse(e.data));
  });
}

// The run's end: its error, or its summary, front and routes.
function finished(state) {
  if (state.error) {
    $("status").textContent = `run failed (exit ${state.error[0]})`;
    show({ message: state.error[1] });
    return;
  }
  $("status").textContent = `done: ${state.result.out}`;
  $("summary").textContent = state.result.summary;
  // The server's own SVG, its text escaped where it was drawn.
  $("front").innerHTML = state.result.pareto_svg;
  for (const point of document.querySelectorAll("#front .point")) {
    point.style.cursor = "pointer";
    point.addEventListener("click", () => pick(Number(point.dataset.index)));
  }
  routes = routesOf(state.result.plan);
  renderMap();
  eventForm();
}

// The adaptation events so far, and the form that adds one.
const events = [];
const CHANGES = { task_failure: ["agent", "task"], agent_lost: ["agent"], mission_probability: ["value"], agent_probability: ["agent", "task", "value"] };

function eventForm() {
  const tasks = spec.tasks.flatMap((t) => ids(t.instances));
  const time = element("input", { id: "event-time", value: events.length ? String(events[events.length - 1].time) : "1" });
  const kind = element("select", { id: "event-change" }, Object.keys(CHANGES).map((k) => element("option", { value: k, text: k })));
  const agent = element("select", { id: "event-agent" }, ids(spec.agents).map((a) => element("option", { value: a, text: a })));
  const task = element("select", { id: "event-task" }, tasks.map((t) => element("option", { value: t, text: t })));
  const value = element("input", { id: "event-value", value: "0.9" });
  const add = element("button", { id: "add-event", type: "button", text: "Add event" });
  add.addEventListener("click", () => {
    const event = { time: Number(time.value), change: kind.value };
    for (const k of CHANGES[kind.value]) event[k] = k === "value" ? Number(value.value) : { agent, task }[k].value;
    events.push(event);
    $("events").replaceChildren(...events.map((e) => element("li", { text: JSON.stringify(e) })));
  });
  $("event-form").replaceChildren(element("label", { text: "time " }), time, kind, agent, task, value, add);
}

async function adapt() {
  const r = await api("/api/adapt", { events });
  const body = await r.json();
  // An event refused (422) comes with the decisions before it, and its error at its place.
  if (body.table !== undefined) $("decisions").textContent = body.table;
  show(body.table !== undefined ? body.error : body);
}

// A plan of the front: its bounds, its timeline, and its behaviour tree to download.
async function pick(n) {
  const r = await api(`/api/solution?n=${n}`);
  const body = await r.json();
  if (!r.ok) {
    show(body);
    return;
  }
  const s = body.solution;
  const bounds = Object.entries(s.max_attempts)
    .filter(([, tasks]) => Object.keys(tasks).length)
    .map(([agent, tasks]) => `${agent}: ${Object.entries(tasks).map(([t, k]) => `${t}=${k}`).join(" ")}`);
  const link = element("a", { id: "behaviortree", href: `/api/behaviortree?n=${n}&token=${token}`, download: `behaviortree-${n}.xml`, text: `behaviour tree of plan #${n}` });
  const box = $("solution");
  box.replaceChildren(
    element("h3", { text: `Plan #${n}: P[success] ${s.probability_of_success.toFixed(9)}, E[cost] ${s.expected_cost.toFixed(6)}${s.feasible ? "" : " (infeasible)"}` }),
    element("pre", { class: "bounds", text: bounds.join("\n") }),
    link,
  );
  const timeline = element("div", { class: "timeline" });
  timeline.innerHTML = body.timeline;
  box.append(timeline);
}

// Each agent's stops in plan order: its start, then where each of its moves ends.
function routesOf(plan) {
  const by = new Map();
  for (const a of plan.actions) {
    if (a.kind !== "move") continue;
    if (!by.has(a.agent)) by.set(a.agent, [a.from]);
    by.get(a.agent).push(a.to);
  }
  return [...by].map(([agent, stops]) => ({ agent, stops }));
}

function distances() {
  const at = Object.fromEntries(spec.locations.map((l) => [l.id, l.coordinates]));
  for (const p of spec.paths) {
    const [a, b] = [at[p.start_location], at[p.end_location]];
    if (a && b) p.distance = Math.round(Math.hypot(a.x - b.x, a.y - b.y) * 100) / 100;
  }
}

async function load() {
  const r = await api("/api/spec");
  const body = await r.json();
  if (!r.ok) {
    show(body);
    return;
  }
  $("file").textContent = body.file;
  spec = body.text === null ? structuredClone(NEW_SPEC) : JSON.parse(body.text);
  for (const k of ["locations", "paths", "tasks", "agents"]) spec[k] ||= [];
  $("save").addEventListener("click", save);
  $("run").addEventListener("click", run);
  $("adapt").addEventListener("click", adapt);
  $("cancel").addEventListener("click", () => api("/api/cancel", {}));
  $("undo").addEventListener("click", undo);
  // Ctrl+Z outside a field (a field keeps its own undo of what is typed in it).
  document.addEventListener("keydown", (e) => {
    if ((e.ctrlKey || e.metaKey) && e.key === "z" && !(e.target instanceof HTMLInputElement)) {
      e.preventDefault();
      undo();
    }
  });
  $("distances").addEventListener("click", () => {
    distances();
    changed(true);
  });
  $("add-location").addEventListener("click", () => {
    spec.locations.push({ id: `l${spec.locations.length + 1}`, coordinates: { x: 0, y: 0 } });
    changed(true);
  });
  $("add-path").addEventListener("click", () => {
    const where = ids(spec.locations);
    spec.paths.push({ start_location: where[0], end_location: where[1] || where[0], distance: 1 });
    changed(true);
  });
  attachDrag();
  renderTables();
  renderMap();
  check();
}

load();
