// hut-mj console: the page of `hut console`. Plain JS, no build step.
// The server sends the whole state when the page connects ("init") and an "update" after each
// decision; the page sends commands and pacing controls, each answered with a reply or refusal.
"use strict";

const S = {
  scenario: null, now: null, messages: [], tracks: [], selected: null,
  wall: 0, threatKey: "", threat: null, ws: null, planShown: null, plansKey: "",
  holding: false, heldAtEnd: false, answer: null,
  // the renders of the page's other scripts (pilot.js), called after the page's own; a script
  // registers here rather than as a global: `window.pilot` names the element #pilot until a
  // script assigns it, and a message may come in before the next script has run
  panels: [],
};
const $ = (id) => document.getElementById(id);

// ------------------------------------------------------------------ the connection

function connect() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const ws = new WebSocket(`${scheme}://${location.host}/ws${location.search}`);
  S.ws = ws;
  ws.onopen = () => status("connected", "ok");
  ws.onclose = () => { status("disconnected: reconnecting…", "bad"); setTimeout(connect, 1000); };
  ws.onmessage = (event) => receive(JSON.parse(event.data));
}

function status(text, kind) { const el = $("connection"); el.textContent = text; el.className = "status " + kind; }

function send(obj) {
  if (!S.ws || S.ws.readyState !== WebSocket.OPEN) { toast("not connected: the command was not sent", false); return; }
  S.ws.send(JSON.stringify(obj));
}

function command(kind, fields) { send({ type: "command", kind, ...fields }); }

function receive(data) {
  if (data.type === "init") {
    S.scenario = data.scenario; S.messages = []; S.tracks = [];
    $("messages").textContent = "";
    S.planShown = null; S.plansKey = ""; S.answer = null;
    buildTable(); buildCommands(); renderAnswer();
  } else if (data.type === "reply" || data.type === "refused") {
    toast(data.text, data.ok);
    if (!data.ok) addMessage({ time: S.now ? S.now.time : 0, agent: "console", kind: "refused", text: "refused: " + data.text, data: {} });
    return;
  }
  if (data.type !== "init" && data.type !== "update") return;
  for (const m of data.messages) { S.messages.push(m); addMessage(m); }
  for (const t of data.tracks) S.tracks.push(t);
  S.now = data; S.wall = performance.now();
  render();
}

function toast(text, ok) { const el = $("toast"); el.textContent = text; el.className = ok ? "ok" : "bad"; }

// ------------------------------------------------------------------ time

function nowTime() {  // mission time now, between decisions as the clock runs
  const n = S.now;
  if (!n) return 0;
  if (n.paused || n.over || !n.started || !n.speed) return n.time;
  const dt = S.scenario.decision_interval;
  return n.time + Math.min(dt, (performance.now() - S.wall) / 1000 * n.speed);
}

// A veto must reach the team before the decision at its deadline: the last decision that can
// take it up is one decision earlier.
function closes(p) { return p.deadline === null ? null : p.deadline - S.scenario.decision_interval; }

// ------------------------------------------------------------------ messages

function addMessage(m) {
  const box = $("messages");
  if (isFly(m) && box.lastElementChild && box.lastElementChild.dataset.fly) {  // the pilot's stream: one line
    const last = box.lastElementChild, n = Number(last.dataset.fly) + 1;
    last.dataset.fly = n;
    last.querySelector(".t").textContent = `${Math.round(m.time)} s`;
    last.querySelector(".text").textContent = `${m.text} (x${n} in a row)`;
    return;
  }
  const el = document.createElement("div");
  if (isFly(m)) el.dataset.fly = 1;
  let kind = m.kind;
  if (m.kind === "command" && m.data && m.data.outcome === "rejected") kind = "command rejected";
  el.className = "msg " + kind;
  const t = document.createElement("span"); t.className = "t"; t.textContent = `${Math.round(m.time)} s`;
  const text = document.createElement("span"); text.className = "text"; text.textContent = m.text;
  el.append(t, text);
  if (m.kind === "evaluation" && m.data && m.data.projection) el.append(figuresTable(m.data.projection, m.data.verdict));
  noteAnswer(m);
  if (m.kind === "proposal" && m.data && m.data.proposal) {
    const p = m.data.proposal;
    el.dataset.proposal = p.id;
    el.dataset.agent = p.agent;
    el.dataset.proposalKind = p.kind;
    const answer = document.createElement("span"); answer.className = "answer";
    const advice = p.kind === "advice";  // the team advises against the person's command
    const accept = document.createElement("button");
    accept.className = "accept";
    accept.textContent = advice ? "follow the advice" : p.deadline === null ? "authorise" : "accept";
    accept.onclick = () => command(p.deadline === null ? "authorize" : "accept", { proposal: p.id });
    const veto = document.createElement("button"); veto.className = "veto"; veto.textContent = advice ? "insist" : "veto";
    veto.onclick = () => command(advice ? "insist" : "veto", { proposal: p.id });
    const countdown = document.createElement("span"); countdown.className = "countdown";
    answer.append(accept, veto, countdown);
    el.append(answer);
  }
  const follow = !S.holding && atEnd(box);
  box.append(el);
  if (follow) box.scrollTop = box.scrollHeight;
}

function isFly(m) {
  return m.kind === "command" && m.data && m.data.command && m.data.command.kind === "fly" && m.data.outcome === "accepted";
}

// A projection's figures, per candidate: what the team's answer rests on.
function figuresTable(projection, verdict) {
  const table = document.createElement("table");
  table.className = "figures" + (verdict ? " " + verdict : "");
  const head = table.insertRow();
  for (const h of ["candidate", "P(success)", "P(MAV lost)", "exposure Ts s", "return", "n"]) {
    const th = document.createElement("th"); th.textContent = h; head.append(th);
  }
  const pm = (pair) => `${pair[0].toFixed(1)} \u00b1 ${pair[1].toFixed(1)}`;
  for (const [name, f] of Object.entries(projection.figures || {})) {
    const row = table.insertRow();
    row.dataset.candidate = name;
    for (const v of [name, f.success.toFixed(2), f.mav_lost.toFixed(2), pm(f.exposure), pm(f.return), String(f.rollouts)]) {
      row.insertCell().textContent = v;
    }
  }
  const note = table.createCaption();
  note.textContent = `${projection.rollouts} rollouts of ${projection.horizon} s each (mean \u00b1 sd)` + (projection.cut ? `; ${projection.cut}` : "");
  return table;
}

// ------------------------------------------------------------------ the team's answer to the person's command

function commandKey(c) {
  return c ? [c.kind, c.aircraft, c.other, c.place, c.target, c.role, c.unit, c.time].join("|") : "";
}

// The evaluation of a command sent from the console, the advice that holds it, and what became of it.
function noteAnswer(m) {
  const d = m.data || {};
  if (m.kind === "evaluation" && d.subject === "command" && d.about && d.about.source === "console") {
    S.answer = { time: m.time, about: d.about, verdict: d.verdict, reason: d.reason, projection: d.projection,
                 advice: null, outcome: null };
  } else if (!S.answer) {
    return;
  } else if (m.kind === "proposal" && d.proposal && d.proposal.kind === "advice"
             && commandKey(d.proposal.data.command) === commandKey(S.answer.about)) {
    S.answer.advice = d.proposal;
  } else if (m.kind === "command" && d.command && commandKey(d.command) === commandKey(S.answer.about)) {
    S.answer.outcome = m.text;
  } else if (m.kind === "decision" && S.answer.advice && d.decision && d.decision.proposal
             && d.decision.proposal.id === S.answer.advice.id) {
    S.answer.outcome = d.decision.outcome === "vetoed" ? "you insisted: the command runs" : "the team's advice runs";
  } else {
    return;
  }
  renderAnswer();
}

function renderAnswer() {
  const box = $("answer");
  box.textContent = "";
  const a = S.answer;
  if (!a) { box.hidden = true; return; }
  box.hidden = false;
  const c = a.about;
  const head = document.createElement("div");
  head.className = "verdict " + a.verdict;
  head.textContent = `the team's answer to your ${c.kind} ${[c.aircraft, c.other, c.place, c.target, c.role].filter(Boolean).join(" ")} `
    + `(t=${Math.round(a.time)} s): ${a.verdict}`;
  const reason = document.createElement("div"); reason.className = "reason"; reason.textContent = a.reason;
  box.append(head, reason);
  if (a.projection) box.append(figuresTable(a.projection, a.verdict));
  if (a.advice) {
    const row = document.createElement("div"); row.className = "row";
    row.dataset.proposal = a.advice.id;
    const follow = document.createElement("button"); follow.className = "accept"; follow.textContent = "follow the advice";
    follow.onclick = () => command("accept", { proposal: a.advice.id });
    const insist = document.createElement("button"); insist.className = "veto"; insist.textContent = "insist";
    insist.onclick = () => command("insist", { proposal: a.advice.id });
    row.append(follow, insist);
    box.append(row);
  }
  if (a.outcome) { const o = document.createElement("div"); o.className = "outcome"; o.textContent = a.outcome; box.append(o); }
  updateProposals();
}

// The list follows the newest message, except while the pointer is over it: what the person aims
// at (a veto button) stays put; leaving the list catches up if it was following.
function atEnd(box) { return box.scrollHeight - box.scrollTop - box.clientHeight < 40; }
function holdMessages(on) {
  const box = $("messages");
  if (on) { S.holding = true; S.heldAtEnd = atEnd(box); return; }
  S.holding = false;
  if (S.heldAtEnd) box.scrollTop = box.scrollHeight;
}

function updateProposals() {
  if (!S.now) return;
  const open = new Map((S.now.pending || []).map((p) => [p.id, p]));
  const now = nowTime();
  for (const el of document.querySelectorAll("#answer .row[data-proposal]")) {
    const p = open.get(Number(el.dataset.proposal)), end = p ? closes(p) : null;
    el.querySelectorAll("button").forEach((b) => { b.disabled = !p || S.now.over || (end !== null && end - now <= 0); });
  }
  for (const el of document.querySelectorAll(".msg.proposal")) {
    const p = open.get(Number(el.dataset.proposal));
    const countdown = el.querySelector(".countdown");
    const buttons = el.querySelectorAll("button");
    if (!p || S.now.over) {
      el.classList.remove("open");
      buttons.forEach((b) => { b.disabled = true; });
      if (countdown) countdown.textContent = "closed";
      continue;
    }
    el.classList.add("open");
    const end = closes(p);
    if (end === null) { countdown.textContent = "waits for you"; buttons.forEach((b) => { b.disabled = false; }); continue; }
    const left = end - now;
    countdown.textContent = left > 0 ? `${left.toFixed(1)} s to veto` : "closing";
    buttons.forEach((b) => { b.disabled = left <= 0; });
  }
}

// ------------------------------------------------------------------ the aircraft table

function buildTable() {
  const body = document.querySelector("#aircraft tbody");
  body.textContent = "";
  for (const a of S.scenario.team) {
    const tr = document.createElement("tr");
    tr.dataset.name = a.name;
    tr.innerHTML = `<td><span class="dot"></span>${a.name}</td>`
      + `<td class="sam"></td><td class="radar"></td><td class="altitude"></td><td class="score"></td>`
      + `<td class="security"><span class="bar"><i></i></span><span class="value"></span></td>`
      + `<td class="missiles"></td><td class="doing"></td>`;
    tr.querySelector(".dot").style.background = S.scenario.colours[a.name];  // CSSOM: the page's CSP takes no inline style
    tr.onclick = () => select(a.name);
    body.append(tr);
  }
}

// What the page may name (the scenario's rules): formations to select, places and targets to
// assign, whom to swap with.
function buildCommands() {
  const r = S.scenario.rules;
  const formations = $("formations");
  formations.textContent = "";
  for (const name of Object.keys(r.formations)) {
    const b = document.createElement("button");
    b.textContent = name; b.dataset.formation = name; b.title = r.formations[name].join(" + ");
    b.onclick = () => select(name);
    formations.append(b);
  }
  const what = $("assign-what");
  what.textContent = "";
  for (const name of r.places.concat(r.targets)) what.append(new Option(name, name));
  const role = $("role");
  role.textContent = "";
  for (const name of r.roles) role.append(new Option(name, name));
  const other = $("swap-with");
  other.textContent = "";
  for (const name of S.scenario.team.map((a) => a.name).concat(Object.keys(r.formations))) other.append(new Option(name, name));
  assignChanged();
}

function isFormation(name) { return !!(S.scenario && name in S.scenario.rules.formations); }
function members(name) { return isFormation(name) ? S.scenario.rules.formations[name] : [name]; }
function assignChanged() { $("role").disabled = !S.scenario.rules.targets.includes($("assign-what").value); }

function select(name) {
  S.selected = name;
  $("selected").textContent = name || "none";
  const chosen = name ? members(name) : [];
  for (const tr of document.querySelectorAll("#aircraft tbody tr")) tr.classList.toggle("selected", chosen.includes(tr.dataset.name));
  for (const b of document.querySelectorAll("#formations button")) b.classList.toggle("active", b.dataset.formation === name);
  drawMap();
}

// An assignment of the selected aircraft or formation: a task location (its search) or a target
// (in the role chosen).
function assign(what) {
  if (!S.selected) { toast("select an aircraft or a formation first (the map, the table or the formation buttons)", false); return; }
  const fields = { aircraft: S.selected };
  if (S.scenario.rules.targets.includes(what)) { fields.target = what; fields.role = $("role").value; }
  else fields.place = what;
  command("assign", fields);
}

// The feed's sites the team lacks or misplaces, each with a report button.
function renderUnknown() {
  const list = $("unknown");
  const items = S.now.unknown || [];
  const key = items.map((u) => `${u.name}:${u.x}:${u.y}:${u.team}`).join(",");
  if (list.dataset.key === key) return;
  list.dataset.key = key;
  list.textContent = "";
  if (!items.length) { list.textContent = "none: the team's picture holds every site your feed shows"; return; }
  for (const u of items) {
    const row = document.createElement("div");
    row.className = "site"; row.dataset.unit = u.name;
    const text = document.createElement("span");
    text.textContent = `${u.name} at (${Math.round(u.x)}, ${Math.round(u.y)}) m: `
      + (u.team ? `the team has it at (${Math.round(u.team[0])}, ${Math.round(u.team[1])}) m` : "the team lacks it");
    const b = document.createElement("button"); b.textContent = "report"; b.className = "report";
    b.onclick = () => report(u);
    row.append(text, b);
    list.append(row);
  }
}

function report(u) { command("report", { unit: u.name, x: Math.round(u.x), y: Math.round(u.y) }); }

function renderTable() {
  for (const a of S.now.aircraft) {
    const tr = document.querySelector(`#aircraft tr[data-name="${a.name}"]`);
    if (!tr) continue;
    tr.classList.toggle("lost", !a.alive);
    tr.dataset.course = a.course; tr.dataset.x = a.x; tr.dataset.y = a.y;
    tr.querySelector(".sam").textContent = a.sam_entries;
    tr.querySelector(".radar").textContent = a.radar_entries;
    tr.querySelector(".altitude").textContent = Math.round(a.altitude);
    tr.querySelector(".score").textContent = a.score.toFixed(2);
    const sec = a.security;
    const bar = tr.querySelector(".bar i");
    bar.style.width = `${Math.max(0, Math.min(100, sec))}%`;
    bar.style.background = sec > 66 ? "#4a4" : sec > 33 ? "#e0a400" : "#c33";
    tr.querySelector(".security .value").textContent = Math.round(sec);
    tr.querySelector(".missiles").textContent = a.missiles;
    tr.querySelector(".doing").textContent = a.alive ? (a.doing || "-") + (a.link ? "" : " (no link)") : "lost";
  }
}

// ------------------------------------------------------------------ the map

function frame() {
  const c = $("map"), b = S.scenario.bounds;
  const scale = c.width / (b.x1 - b.x0);
  return {
    toCanvas: (x, y) => [(x - b.x0) * scale, (b.y1 - y) * scale],
    toWorld: (px, py) => [b.x0 + px / scale, b.y1 - py / scale],
    scale,
  };
}

function threatImage() {
  const key = (S.now.units || []).map((u) => `${u.row}:${u.alive ? 1 : 0}`).join(",");
  if (key !== S.threatKey) {
    S.threatKey = key;
    const img = new Image();
    img.onload = () => { S.threat = img; drawMap(); };
    img.src = `/api/threat.png?v=${encodeURIComponent(key)}&t=${S.now.version}${location.search.replace("?", "&")}`;
  }
  return S.threat;
}

function drawMap() {
  if (!S.scenario || !S.now) return;
  const c = $("map"), g = c.getContext("2d"), f = frame();
  g.clearRect(0, 0, c.width, c.height);
  const img = threatImage();
  if (img) { g.globalAlpha = 0.75; g.drawImage(img, 0, 0, c.width, c.height); g.globalAlpha = 1; }
  // grid every 2 km
  const b = S.scenario.bounds;
  g.strokeStyle = "rgba(0,0,0,0.07)"; g.lineWidth = 1;
  for (let x = Math.ceil(b.x0 / 2000) * 2000; x < b.x1; x += 2000) { const [px] = f.toCanvas(x, 0); line(g, [[px, 0], [px, c.height]]); }
  for (let y = Math.ceil(b.y0 / 2000) * 2000; y < b.y1; y += 2000) { const [, py] = f.toCanvas(0, y); line(g, [[0, py], [c.width, py]]); }
  for (const u of S.now.units || []) {
    const [px, py] = f.toCanvas(u.x, u.y);
    if (u.kind === "target") continue;
    if (u.alive) {
      g.setLineDash([5, 4]); g.strokeStyle = "rgba(220,120,0,0.8)";
      circle(g, px, py, u.radar * f.scale); g.setLineDash([]);
      if (u.kind === "sam") { g.strokeStyle = "#a00"; g.lineWidth = 1.5; circle(g, px, py, u.kill * f.scale); g.lineWidth = 1; }
    }
    g.fillStyle = u.alive ? (u.kind === "sam" ? "#a00" : "#d70") : "#888";
    marker(g, px, py, u.kind === "sam" ? "triangle" : "square", 5);
  }
  S.scenario.task_locations.forEach(([x, y], k) => {
    const [px, py] = f.toCanvas(x, y);
    g.strokeStyle = "#222"; circle(g, px, py, 9); label(g, `TL${k + 1}`, px + 11, py - 8);
  });
  for (const [name, [x, y]] of Object.entries(S.now.stations || {})) {
    const [px, py] = f.toCanvas(x, y); g.strokeStyle = "#222"; line(g, [[px - 5, py], [px + 5, py]]); line(g, [[px, py - 5], [px, py + 5]]);
  }
  for (const u of (S.now.units || []).filter((u) => u.kind === "target")) {
    const [px, py] = f.toCanvas(u.x, u.y);
    g.fillStyle = u.alive ? "#111" : "#888"; marker(g, px, py, u.alive ? "diamond" : "cross", 8); label(g, u.name, px + 10, py + 14);
  }
  for (const u of S.now.unknown || []) {  // the feed's sites the team lacks (or has elsewhere)
    const [px, py] = f.toCanvas(u.x, u.y);
    g.strokeStyle = "#b0c"; g.lineWidth = 2; g.setLineDash([3, 3]);
    if (u.team) { const [tx, ty] = f.toCanvas(u.team[0], u.team[1]); line(g, [[tx, ty], [px, py]]); circle(g, tx, ty, 5); }
    g.setLineDash([]); circle(g, px, py, 11); g.lineWidth = 1;
    g.fillStyle = "#b0c"; g.font = "bold 11px system-ui"; g.fillText(`${u.name}?`, px + 13, py - 6);
  }
  const [bx, by] = f.toCanvas(0, 0); g.fillStyle = "#111"; marker(g, bx, by, "star", 9); label(g, "Base", bx + 10, by - 8);
  const names = S.scenario.team.map((a) => a.name);
  names.forEach((name, i) => {   // tracks
    g.strokeStyle = S.scenario.colours[name]; g.lineWidth = 1.6;
    line(g, S.tracks.map((t) => f.toCanvas(t[i][0], t[i][1])));
  });
  for (const [name, route] of Object.entries(S.now.routes || {})) {  // routes
    g.strokeStyle = S.scenario.colours[name]; g.lineWidth = 1.3;
    g.setLineDash([7, 5]); line(g, route.now.map(([x, y]) => f.toCanvas(x, y)));
    if (route.planned.length) {
      const last = route.now[route.now.length - 1];
      g.setLineDash([2, 4]); line(g, [last].concat(route.planned).map(([x, y]) => f.toCanvas(x, y)));
    }
    g.setLineDash([]);
  }
  g.lineWidth = 1;
  for (const a of S.now.aircraft) {  // aircraft
    const [px, py] = f.toCanvas(a.x, a.y);
    const heading = -a.course * Math.PI / 180;
    g.save(); g.translate(px, py); g.rotate(heading);
    g.fillStyle = a.alive ? S.scenario.colours[a.name] : "#777"; g.strokeStyle = "#000";
    g.beginPath(); g.moveTo(11, 0); g.lineTo(-7, 6); g.lineTo(-4, 0); g.lineTo(-7, -6); g.closePath(); g.fill(); g.stroke();
    g.restore();
    if (S.selected && members(S.selected).includes(a.name)) { g.strokeStyle = "#2f7dd1"; g.lineWidth = 2; circle(g, px, py, 15); g.lineWidth = 1; }
    if (S.now.manual && S.now.manual[a.name]) { g.strokeStyle = "#e06000"; g.lineWidth = 2; g.setLineDash([2, 2]); circle(g, px, py, 19); g.setLineDash([]); g.lineWidth = 1; }
    label(g, a.name, px + 12, py + 4);
  }
}

function line(g, pts) { if (pts.length < 2) return; g.beginPath(); g.moveTo(...pts[0]); for (const p of pts.slice(1)) g.lineTo(...p); g.stroke(); }
function circle(g, x, y, r) { g.beginPath(); g.arc(x, y, r, 0, 2 * Math.PI); g.stroke(); }
function label(g, text, x, y) { g.fillStyle = "#111"; g.font = "11px system-ui"; g.fillText(text, x, y); }
function marker(g, x, y, shape, r) {
  g.beginPath();
  if (shape === "triangle") { g.moveTo(x, y - r); g.lineTo(x + r, y + r); g.lineTo(x - r, y + r); }
  else if (shape === "square") { g.rect(x - r * 0.8, y - r * 0.8, r * 1.6, r * 1.6); }
  else if (shape === "diamond") { g.moveTo(x, y - r); g.lineTo(x + r, y); g.lineTo(x, y + r); g.lineTo(x - r, y); }
  else if (shape === "cross") { g.lineWidth = 3; g.strokeStyle = g.fillStyle; line(g, [[x - r, y - r], [x + r, y + r]]); line(g, [[x - r, y + r], [x + r, y - r]]); g.lineWidth = 1; return; }
  else if (shape === "star") { for (let k = 0; k < 10; k++) { const a = -Math.PI / 2 + k * Math.PI / 5, rr = k % 2 ? r / 2.3 : r; g.lineTo(x + rr * Math.cos(a), y + rr * Math.sin(a)); } }
  g.closePath(); g.fill();
}

function mapClick(event) {
  if (!S.scenario || !S.now) return;
  const c = $("map"), rect = c.getBoundingClientRect();
  const px = (event.clientX - rect.left) * c.width / rect.width, py = (event.clientY - rect.top) * c.height / rect.height;
  const f = frame();
  let nearest = null, best = 16;
  for (const a of S.now.aircraft) {
    if (!a.alive) continue;
    const [ax, ay] = f.toCanvas(a.x, a.y), d = Math.hypot(ax - px, ay - py);
    if (d < best) { best = d; nearest = a.name; }
  }
  if (nearest) { select(nearest); return; }
  const near = (x, y, r) => { const [qx, qy] = f.toCanvas(x, y); return Math.hypot(qx - px, qy - py) <= r; };
  const site = (S.now.unknown || []).find((u) => near(u.x, u.y, 12));
  if (site) { report(site); return; }  // a site of the feed the team lacks: report it
  if (!S.selected) { toast("select an aircraft first (click it on the map or in the table)", false); return; }
  const places = S.scenario.task_locations.map(([x, y], k) => ({ name: `TL${k + 1}`, x, y }));
  const targets = (S.now.units || []).filter((u) => u.kind === "target" && u.alive);
  const task = places.find((p) => near(p.x, p.y, 10)) || targets.find((u) => near(u.x, u.y, 10));
  if (task) { assign(task.name); return; }  // a task location or a target: assign it
  if (isFormation(S.selected)) { toast(`${S.selected} takes assign and swap: click a task location or a target, or select an aircraft`, false); return; }
  const [x, y] = f.toWorld(px, py);
  command("goto", { aircraft: S.selected, x: Math.round(x), y: Math.round(y) });
}

// ------------------------------------------------------------------ the Gantt chart and the plan tree

function drawGantt() {
  const c = $("gantt"), g = c.getContext("2d");
  const rows = S.scenario.team.map((a) => a.name);
  const h = 28, top = 22, left = 70;
  c.height = top + rows.length * h + 8;
  g.clearRect(0, 0, c.width, c.height);
  const items = S.now.gantt || [];
  const now = S.now.time;
  let end = Math.max(now + 30, 120);
  for (const r of items) if (r.status !== "abandoned") end = Math.max(end, r.planned[1], r.end || 0);
  const sx = (t) => left + (c.width - left - 10) * t / end;
  g.font = "11px system-ui"; g.fillStyle = "#556";
  for (let t = 0; t <= end; t += end > 900 ? 120 : 60) { g.fillText(`${t}s`, sx(t) - 8, 12); g.fillStyle = "#eee"; g.fillRect(sx(t), top - 4, 1, c.height); g.fillStyle = "#556"; }
  rows.forEach((name, i) => { g.fillStyle = "#222"; g.fillText(name, 4, top + i * h + 17); });
  for (const r of items) {
    for (const agent of r.agents) {
      const i = rows.indexOf(agent);
      if (i < 0) continue;
      const y = top + i * h, colour = S.scenario.colours[agent];
      if (r.status !== "abandoned" || r.start !== null) {  // planned: outlined
        g.strokeStyle = colour; g.lineWidth = 1; g.fillStyle = "rgba(0,0,0,0.03)";
        const x0 = sx(r.planned[0]), w = Math.max(2, sx(r.planned[1]) - x0);
        g.fillRect(x0, y + 2, w, h - 10); g.strokeRect(x0, y + 2, w, h - 10);
      }
      if (r.start !== null) {  // executed: filled
        const stop = r.end !== null ? r.end : now;
        const x0 = sx(r.start), w = Math.max(2, sx(stop) - x0);
        g.fillStyle = colour; g.globalAlpha = r.status === "abandoned" ? 0.35 : 0.8;
        g.fillRect(x0, y + 8, w, h - 16); g.globalAlpha = 1;
        if (r.status === "failed") { g.strokeStyle = "#c00"; g.lineWidth = 2; g.strokeRect(x0, y + 8, w, h - 16); g.lineWidth = 1; }
        if (w > 60) { g.fillStyle = "#000"; g.fillText(r.label.replace(/\(.*/, ""), x0 + 3, y + 18); }
      }
    }
  }
  g.fillStyle = "#c00"; g.fillRect(sx(now), top - 6, 2, c.height);
}

function renderPlans() {
  const plans = S.now.plans || [];
  const key = plans.map((p) => `${p.index}${p.adopted}`).join(",");
  if (key === S.plansKey) return;
  S.plansKey = key;
  const sel = $("plan-select");
  sel.textContent = "";
  for (const p of plans) {
    const o = document.createElement("option");
    o.value = p.index;
    o.textContent = `plan ${p.index} at ${Math.round(p.time)} s${p.found ? "" : " (none found)"}${p.adopted ? "" : " (not adopted)"}: ${p.trigger}`.slice(0, 90);
    sel.append(o);
  }
  const adopted = plans.filter((p) => p.adopted && p.found);
  if (adopted.length) { sel.value = adopted[adopted.length - 1].index; showPlan(Number(sel.value)); }
}

function showPlan(k) {
  if (S.planShown === k) return;
  S.planShown = k;
  $("plan-tree").src = `/api/plan/${k}.svg${location.search}`;
  $("plan-open").href = $("plan-tree").src;
}

// ------------------------------------------------------------------ the page

function render() {
  const n = S.now;
  $("clock").textContent = `${Math.round(n.time)} s`;
  $("goals").textContent = `${n.goals}/2`;
  for (const b of document.querySelectorAll("#modes button")) b.classList.toggle("active", b.dataset.mode === n.mode);
  $("pause").textContent = n.paused || !n.started ? "resume" : "pause";
  if (n.speed) $("speed").value = String(n.speed);
  const banner = $("banner");
  if (n.error) { banner.hidden = false; banner.className = "failed"; banner.textContent = `the mission stopped on an error: ${n.error}`; }
  else if (n.over && n.outcome) {
    const o = n.outcome;
    banner.hidden = false; banner.className = o.success ? "success" : "failed";
    banner.textContent = `mission ${o.success ? "accomplished" : "failed (" + o.end + ")"} at ${Math.round(o.mission_time)} s: `
      + `${o.targets_destroyed}/2 targets, ${o.missiles_fired} missiles, ${o.lost.length} aircraft lost`
      + (n.outputs ? ` - outputs in ${n.outputs}` : "");
  } else if (!n.started) { banner.hidden = false; banner.className = ""; banner.textContent = "paused before the start: press resume"; }
  else banner.hidden = true;
  const view = $("view3d");
  if (n.view_url && !view.dataset.url) {
    const loopback = ["127.0.0.1", "localhost", "[::1]"].includes(location.hostname);
    view.dataset.url = n.view_url;
    if (loopback) { const frame = document.createElement("iframe"); frame.src = n.view_url; frame.title = "3D view (meshcat)"; view.append(frame); }
    else view.innerHTML = `<div class="note">The 3D view (meshcat) is served on the console machine's loopback only: ${n.view_url}</div>`;
  } else if (!n.view_url && !view.dataset.url && !view.textContent) {
    view.innerHTML = '<div class="note">3D view off (hut console --no-3d)</div>';
  }
  renderTable(); renderUnknown(); updateProposals(); drawMap(); drawGantt(); renderPlans();
  for (const panel of S.panels) panel();
}

function tick() { if (S.now) updateProposals(); }

$("map").addEventListener("click", mapClick);
$("messages").addEventListener("pointerenter", () => holdMessages(true));
$("messages").addEventListener("pointerleave", () => holdMessages(false));
for (const b of document.querySelectorAll("#modes button")) b.onclick = () => command("mode", { mode: b.dataset.mode });
$("pause").onclick = () => send({ type: "control", action: S.now && !S.now.paused && S.now.started ? "pause" : "resume" });
$("speed").onchange = (e) => send({ type: "control", action: "speed", value: Number(e.target.value) });
for (const b of document.querySelectorAll("#commands button[data-command]")) {
  b.onclick = () => {
    if (!S.selected) { toast("select an aircraft first (click it on the map or in the table)", false); return; }
    if (isFormation(S.selected)) { toast(`${S.selected} takes assign and swap; select one of its aircraft for ${b.dataset.command}`, false); return; }
    const kind = b.dataset.command, fields = { aircraft: S.selected };
    if (kind === "search") fields.place = $("place").value;
    if (kind === "strike") fields.target = $("target").value;
    command(kind, fields);
  };
}
$("assign-what").onchange = assignChanged;
$("assign").onclick = () => assign($("assign-what").value);
$("swap").onclick = () => {
  if (!S.selected) { toast("select an aircraft or a formation first, then whom it swaps with", false); return; }
  command("swap", { aircraft: S.selected, other: $("swap-with").value });
};
$("plan-select").onchange = (e) => showPlan(Number(e.target.value));
setInterval(tick, 100);

// for tests and scripts: the state and the map's frame
window.hut = {
  state: () => S.now, scenario: () => S.scenario, messages: () => S.messages, answer: () => S.answer,
  send, sendRaw: (text) => S.ws.send(text),
  clientPoint: (x, y) => {  // page coordinates of a world point on the map
    const c = $("map"), rect = c.getBoundingClientRect(), [px, py] = frame().toCanvas(x, y);
    return [rect.left + px * rect.width / c.width, rect.top + py * rect.height / c.height];
  },
};
connect();
