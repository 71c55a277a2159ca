// hut-mj console: the pilot's hand on the MAV, from the keyboard and the browser's Gamepad API.
// Each change of a setpoint is sent as a `fly` command (roll rad, speed m/s, altitude m), at most
// one every SEND_EVERY ms; what the pilot has not touched is left out, and the autopilot holds it
// (wings level, the transit speed, the mission altitude). Escape (or the gamepad's B button, or
// the page's button) sends `resume`: the autopilot takes the MAV back to its plan. Uses the
// page's globals of console.js (S, $, command, toast, nowTime).
"use strict";

(() => {
  const STEP = { roll: 5, speed: 1, altitude: 50 };  // one key press: deg, m/s, m
  const KEYS = {
    ArrowLeft: ["roll", -1], ArrowRight: ["roll", 1], ArrowUp: ["speed", 1], ArrowDown: ["speed", -1],
    PageUp: ["altitude", 1], PageDown: ["altitude", -1], w: ["altitude", 1], s: ["altitude", -1],
    W: ["altitude", 1], S: ["altitude", -1],
  };
  const SEND_EVERY = 250;  // ms: at most 4 fly commands a second (a page may send 10)
  const DEAD = 0.15;  // the gamepad's dead zone, of full deflection
  const PAD_RATE = { speed: 5, altitude: 100 };  // full deflection of a gamepad stick: m/s and m per second
  const P = {
    on: false, set: { roll: null, speed: null, altitude: null }, dirty: false, last: -Infinity, sentAt: null,
    pad: null, padRoll: false, padButton: false, padTime: null,
  };

  const rules = () => S.scenario.rules;
  const pilot = () => (S.now && S.now.aircraft || []).find((a) => a.name === rules().pilot);
  const manual = () => (S.now && S.now.manual || {})[rules().pilot] || null;
  const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));

  // Why the MAV cannot be flown by hand now (null: it can).
  function cannot() {
    if (!S.scenario || !S.now) return "the mission has not started";
    if (S.now.over) return "the mission is over";
    const a = pilot();
    if (!a || !a.alive) return `${rules().pilot} is lost`;
    if (S.now.mode === "autonomous") return "autonomous mode takes no commands: switch to following or mixed to fly the MAV";
    return null;
  }

  function bands(axis) {
    const r = rules();
    return axis === "roll" ? [-r.roll, r.roll] : r[axis];
  }

  // Where a key press starts from: what is commanded, else wings level, the speed and the altitude now.
  function current(axis) {
    if (P.set[axis] !== null) return P.set[axis];
    const a = pilot();
    if (axis === "roll") return 0;
    if (axis === "speed") return Math.round(a.airspeed);
    return Math.round(a.altitude / 10) * 10;
  }

  function take(axis, value) {
    const why = cannot();
    if (why) { toast(`not flown: ${why}`, false); return; }
    const [lo, hi] = bands(axis);
    const v = clamp(value, lo, hi);
    if (P.on && P.set[axis] === v) return;
    P.set[axis] = v; P.on = true; P.dirty = true;
    render();
  }

  function release() {
    const flying = P.on || manual();
    P.on = false; P.dirty = false; P.set = { roll: null, speed: null, altitude: null }; P.padRoll = false;
    if (flying && !cannot()) command("resume", { aircraft: rules().pilot });
    else if (!flying) toast(`${rules().pilot} is under its autopilot already`, true);
    render();
  }

  function flush() {
    if (!P.dirty || !P.on || performance.now() - P.last < SEND_EVERY) return;
    if (cannot()) { P.dirty = false; return; }
    const fields = { aircraft: rules().pilot };
    if (P.set.roll !== null) fields.roll = P.set.roll * Math.PI / 180;
    if (P.set.speed !== null) fields.speed = P.set.speed;
    if (P.set.altitude !== null) fields.altitude = P.set.altitude;
    command("fly", fields);
    P.last = performance.now(); P.dirty = false; P.sentAt = nowTime();
  }

  function keydown(event) {
    if (!S.scenario || event.ctrlKey || event.metaKey || event.altKey) return;
    const tag = event.target && event.target.tagName;
    if (tag === "INPUT" || tag === "SELECT" || tag === "TEXTAREA") return;
    if (event.key === "Escape") { event.preventDefault(); release(); return; }
    const key = KEYS[event.key];
    if (!key) return;
    event.preventDefault();
    const [axis, sign] = key;
    take(axis, current(axis) + sign * STEP[axis]);
  }

  // The first gamepad present: left stick across is the bank (its deflection, once moved out of the
  // dead zone), left stick back and forth climbs and descends (back: climb, as an aircraft's stick),
  // right stick up and down speeds up and slows down; button 1 (B) gives the MAV back.
  function poll() {
    let pads = [];
    try {  // served to secure contexts only (the loopback is one): elsewhere there is none, or it throws
      pads = navigator.getGamepads ? Array.from(navigator.getGamepads()).filter((g) => g && g.connected) : [];
    } catch (error) { pads = []; }
    const pad = pads[0] || null;
    P.pad = pad ? pad.id : null;
    if (!pad || !S.scenario || !S.now) { P.padTime = null; return; }
    const now = performance.now(), dt = P.padTime === null ? 0 : Math.min(0.5, (now - P.padTime) / 1000);
    P.padTime = now;
    const axis = (k) => { const v = pad.axes[k] || 0; return Math.abs(v) < DEAD ? 0 : Math.sign(v) * (Math.abs(v) - DEAD) / (1 - DEAD); };
    const button = !!(pad.buttons[1] && pad.buttons[1].pressed);
    if (button && !P.padButton) release();
    P.padButton = button;
    if (button || cannot()) return;
    const roll = axis(0), climb = axis(1), faster = -axis(3);
    if (roll !== 0) P.padRoll = true;
    if (P.padRoll) { const v = Math.round(roll * rules().roll); if (!P.on || P.set.roll !== v) take("roll", v); }
    if (climb !== 0) take("altitude", Math.round(current("altitude") + climb * PAD_RATE.altitude * dt));
    if (faster !== 0) take("speed", Math.round((current("speed") + faster * PAD_RATE.speed * dt) * 10) / 10);
  }

  // Keep the page's hand in step with the mission's: a MAV flown by hand from another page (or
  // before a reload) is taken over where it is; a hand the mission dropped (the MAV was lost, the
  // command was rejected) is let go.
  function sync() {
    if (!S.now || !S.scenario) return;
    const m = manual();
    if (m && !P.on) { P.on = true; P.set = { roll: m.roll, speed: m.speed, altitude: m.altitude }; }
    const waited = P.sentAt !== null && S.now.time > P.sentAt + 3 * S.scenario.decision_interval;
    if (!m && P.on && !P.dirty && waited) { P.on = false; P.set = { roll: null, speed: null, altitude: null }; P.padRoll = false; }
  }

  function render() {
    if (!S.scenario) return;
    sync();
    const a = pilot(), m = manual(), box = $("pilot");
    box.classList.toggle("manual", !!m);
    const shown = (axis, unit, now) => {
      const v = P.on ? P.set[axis] : null;
      const held = v === null ? "autopilot" : `${v > 0 && axis === "roll" ? "+" : ""}${v}${unit}`;
      return `${held} (now ${now})`;
    };
    $("pilot-state").textContent = m ? `${rules().pilot} flown by hand since t=${Math.round(m.since)} s`
      : P.on ? `${rules().pilot}: your setpoints are on their way` : `${rules().pilot} under its autopilot`;
    $("pilot-roll").textContent = shown("roll", "\u00b0", a ? `${a.roll > 0 ? "+" : ""}${a.roll.toFixed(0)}\u00b0` : "-");
    $("pilot-speed").textContent = shown("speed", " m/s", a ? `${a.airspeed.toFixed(1)} m/s` : "-");
    $("pilot-altitude").textContent = shown("altitude", " m", a ? `${Math.round(a.altitude)} m` : "-");
    $("pilot-pad").textContent = P.pad ? `gamepad: ${P.pad}` : "no gamepad (connect one and press a button)";
    $("release").disabled = !(P.on || m);
  }

  document.addEventListener("keydown", keydown);
  $("release").onclick = release;
  setInterval(() => { poll(); flush(); }, 50);
  S.panels.push(render);
  render();  // the mission's state may have come in before this script ran
  // for tests and scripts: the page's hand on the MAV
  window.hut.pilot = { render, state: () => ({ on: P.on, set: { ...P.set }, pad: P.pad }) };
})();
