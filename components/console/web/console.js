// The operator page's script (docs/CONSOLE.md, protocol rehab.console.v1 of rehab-console): one WebSocket to
// the console that served the page, live strip charts on <canvas>, the status panels, and the operator's
// commands. Plain JavaScript, no library, no build step.
//
// What it sends: only what the operator clicks (or the E-stop key), one `command` per action, each answered
// by a `result` shown beside the control and in the command log. Nothing on connect or reconnect, nothing
// periodic, no automatic re-arm: losing this page never changes what the actuator does.
//
//   http://127.0.0.1:8765/#token=SECRET   fills the token field (kept in sessionStorage, this tab only) and
//                                         takes it out of the address bar.
'use strict';

(function () {
  const WINDOW_S = 10;          // strip charts show the last 10 s
  const KEEP_S = 12;            // samples kept per series (a little more than the window)
  const MIN_DRAW_MS = 1000 / 30; // at most ~30 redraws per second
  const RESYNC_S = 0.5;         // a stream whose clock jumps by more than this is re-aligned
  const RESULT_TIMEOUT_MS = 5000;
  const STATUS_STALE_S = 3;     // status comes at 2 Hz: 3 s without one is shown
  const SILENT_RECONNECT_S = 10; // an open socket silent this long is closed and reopened
  const TOKEN_KEY = 'rehab.console.token';
  const SUBPROTOCOL = 'rehab.console.v1';

  const colors = {
    setpoint: '#0072b2', actuator: '#d55e00', leg: '#009e73', reference: '#222222',
    shoulder: '#0072b2', elbow: '#cc79a7',
  };
  const $ = (id) => document.getElementById(id);

  // ---------------------------------------------------------------- data
  // One plotted quantity: x in the console's seconds (frame `t`), y in degrees or null (a gap).
  class Series {
    constructor() { this.x = []; this.y = []; }
    push(x, y) {
      this.x.push(x);
      this.y.push(typeof y === 'number' && Number.isFinite(y) ? y : null);
    }
    gap(x) { if (this.y.length && this.y[this.y.length - 1] !== null) this.push(x, null); }
    trim(minX) {
      let k = 0;
      while (k < this.x.length && this.x[k] < minX) ++k;
      if (k > 0) { this.x.splice(0, k); this.y.splice(0, k); }
    }
    clear() { this.x.length = 0; this.y.length = 0; }
  }

  // Each stream has its own time base (the arm's and the setpoints' trial time, the actuator's wall stamp):
  // the page puts them on the console's clock by one offset per stream, set when the stream is first seen
  // and again only when the stream's clock jumps (a replay restarted), so the samples keep their own spacing.
  class StreamClock {
    constructor() { this.offset = null; }
    // Aligns on this frame's latest sample; true when the offset was (re)set.
    align(lastT, frameT) {
      if (this.offset !== null && Math.abs(lastT - this.offset - frameT) <= RESYNC_S) return false;
      this.offset = lastT - frameT;
      return true;
    }
    toX(t) { return t - this.offset; }
    reset() { this.offset = null; }
  }

  const streams = {
    arm: { clock: new StreamClock(), series: { shoulder: new Series(), elbow: new Series() } },
    setpoint: { clock: new StreamClock(), series: { hip: new Series(), knee: new Series() } },
    actuator: { clock: new StreamClock(), series: { hip: new Series(), knee: new Series() } },
    leg: { clock: new StreamClock(), series: { hip: new Series(), knee: new Series() } },
  };
  const references = [];  // restored cycles, newest last: {cycle, xStart, duration, t, hip, knee}
  let latestFrameT = null;   // console seconds of the latest frame
  let latestFrameAt = 0;     // performance.now() when it came
  let thinnedFrames = 0;
  let dirty = true;

  function takeStream(name, block, frameT) {
    const s = streams[name];
    if (!block || !Array.isArray(block.t) || block.t.length === 0) return;
    const t = block.t;
    if (s.clock.align(t[t.length - 1], frameT)) {
      for (const series of Object.values(s.series)) series.gap(s.clock.toX(t[0]));
    }
    for (const [key, series] of Object.entries(s.series)) {
      const values = Array.isArray(block[key]) ? block[key] : [];
      for (let i = 0; i < t.length; ++i) series.push(s.clock.toX(t[i]), i < values.length ? values[i] : null);
      series.trim(frameT - KEEP_S);
    }
  }

  function takeFrame(m) {
    const frameT = typeof m.t === 'number' ? m.t : performance.now() / 1000;
    latestFrameT = frameT;
    latestFrameAt = performance.now();
    if (m.thinned) ++thinnedFrames;
    for (const name of Object.keys(streams)) takeStream(name, m[name], frameT);
    dirty = true;
  }

  function takeReference(m) {
    const t = Array.isArray(m.t) ? m.t : [];
    if (t.length < 2 || typeof m.start_t !== 'number' || !(t[t.length - 1] > 0)) return;
    references.push({
      cycle: m.cycle, startT: m.start_t, duration: t[t.length - 1], t,
      hip: Array.isArray(m.hip) ? m.hip : [], knee: Array.isArray(m.knee) ? m.knee : [],
    });
    while (references.length > 3) references.shift();
    dirty = true;
  }

  // The reference's start_t is on the arm/setpoint time base (the mapper stamps it so): it goes on the
  // console's clock through that stream's offset, once the stream is seen (the console sends the last
  // cycle on connect, before any frame).
  function referenceStart(ref) {
    const clock = streams.setpoint.clock.offset !== null ? streams.setpoint.clock : streams.arm.clock;
    return clock.offset === null ? null : clock.toX(ref.startT);
  }

  // The cycle playing now: the newest one whose start has passed (a cycle is published before it plays).
  function currentReference(now) {
    let oldest = null;
    for (let i = references.length - 1; i >= 0; --i) {
      const xStart = referenceStart(references[i]);
      if (xStart === null) return null;
      oldest = Object.assign({ xStart }, references[i]);
      if (xStart <= now) return oldest;
    }
    return oldest;
  }

  // ---------------------------------------------------------------- charts
  function niceStep(span, count) {
    const raw = span / count;
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    for (const f of [1, 2, 5, 10]) if (raw <= f * mag) return f * mag;
    return 10 * mag;
  }

  // Draws `lines` ({x, y, color, dash, width}) on `canvas` between xmin and xmax; y auto-scaled (at least
  // 10 degrees shown). `xTicks(xmin, xmax)` gives [{x, label}]. `empty` is written when nothing is visible.
  function drawChart(canvas, { xmin, xmax, lines, xTicks, empty }) {
    const dpr = window.devicePixelRatio || 1;
    const cssW = canvas.clientWidth || 300, cssH = canvas.clientHeight || 150;
    if (canvas.width !== Math.round(cssW * dpr) || canvas.height !== Math.round(cssH * dpr)) {
      canvas.width = Math.round(cssW * dpr);
      canvas.height = Math.round(cssH * dpr);
    }
    const ctx = canvas.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = '#fff';
    ctx.fillRect(0, 0, cssW, cssH);
    const left = 46, right = 22, top = 8, bottom = 22;
    const w = cssW - left - right, h = cssH - top - bottom;
    if (w <= 10 || h <= 10) return;

    let ymin = Infinity, ymax = -Infinity, visible = 0;
    for (const l of lines)
      for (let i = 0; i < l.x.length; ++i) {
        const y = l.y[i];
        if (y === null || l.x[i] < xmin || l.x[i] > xmax) continue;
        if (y < ymin) ymin = y;
        if (y > ymax) ymax = y;
        ++visible;
      }
    if (!visible) { ymin = -10; ymax = 10; }
    const pad = Math.max((ymax - ymin) * 0.08, 0.5);
    ymin -= pad; ymax += pad;
    if (ymax - ymin < 10) { const c = (ymax + ymin) / 2; ymin = c - 5; ymax = c + 5; }
    const step = niceStep(ymax - ymin, 4);
    ymin = Math.floor(ymin / step) * step;
    ymax = Math.ceil(ymax / step) * step;
    const px = (x) => left + ((x - xmin) / (xmax - xmin)) * w;
    const py = (y) => top + (1 - (y - ymin) / (ymax - ymin)) * h;

    ctx.font = '12px "DejaVu Sans", Arial, sans-serif';
    ctx.lineWidth = 1;
    ctx.strokeStyle = '#d0d0d0';
    ctx.fillStyle = '#333';
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    for (let y = ymin; y <= ymax + step / 2; y += step) {
      ctx.beginPath(); ctx.moveTo(left, py(y)); ctx.lineTo(left + w, py(y)); ctx.stroke();
      ctx.fillText(`${Math.round(y * 10) / 10}°`, left - 4, py(y));
    }
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    for (const tick of xTicks(xmin, xmax)) {
      ctx.beginPath(); ctx.moveTo(px(tick.x), top); ctx.lineTo(px(tick.x), top + h); ctx.stroke();
      ctx.fillText(tick.label, px(tick.x), top + h + 4);
    }
    ctx.strokeStyle = '#666';
    ctx.strokeRect(left, top, w, h);

    ctx.save();
    ctx.beginPath(); ctx.rect(left, top, w, h); ctx.clip();
    for (const l of lines) {
      ctx.strokeStyle = l.color;
      ctx.lineWidth = l.width || 2;
      ctx.setLineDash(l.dash || []);
      ctx.beginPath();
      let pen = false;
      for (let i = 0; i < l.x.length; ++i) {
        const y = l.y[i];
        if (y === null) { pen = false; continue; }
        if (l.x[i] < xmin - 1 || l.x[i] > xmax + 1) continue;
        if (pen) ctx.lineTo(px(l.x[i]), py(y)); else ctx.moveTo(px(l.x[i]), py(y));
        pen = true;
      }
      ctx.stroke();
    }
    ctx.restore();
    ctx.setLineDash([]);
    if (!visible && empty) {
      ctx.fillStyle = '#555';
      ctx.font = '15px "DejaVu Sans", Arial, sans-serif';
      ctx.textBaseline = 'middle';
      ctx.fillText(empty, left + w / 2, top + h / 2);
    }
  }

  const timeTicks = (xmin, xmax) => {
    const ticks = [];
    for (let s = 0; s <= WINDOW_S; s += 2) ticks.push({ x: xmax - s, label: s === 0 ? 'now' : `−${s} s` });
    return ticks;
  };
  const phaseTicks = () => [0, 25, 50, 75, 100].map((p) => ({ x: p, label: `${p} %` }));

  const line = (series, color, extra) => Object.assign({ x: series.x, y: series.y, color }, extra || {});

  // A series' samples within the reference cycle, on its phase axis (0-100 %).
  function onPhase(series, ref) {
    const x = [], y = [];
    for (let i = 0; i < series.x.length; ++i) {
      const p = ((series.x[i] - ref.xStart) / ref.duration) * 100;
      if (p < 0 || p > 100) continue;
      x.push(p);
      y.push(series.y[i]);
    }
    return { x, y };
  }

  function drawTraining(canvas, joint, now) {
    const ref = currentReference(now);
    if (!ref) {
      drawChart(canvas, { xmin: 0, xmax: 100, lines: [], xTicks: phaseTicks,
                          empty: `${joint}: waiting for a restored cycle` });
      return;
    }
    const refLine = { x: ref.t.map((t) => (t / ref.duration) * 100), y: ref[joint], color: colors.reference,
                      dash: [8, 5], width: 2.5 };
    drawChart(canvas, {
      xmin: 0, xmax: 100, xTicks: phaseTicks, empty: '',
      lines: [
        refLine,
        Object.assign(onPhase(streams.actuator.series[joint], ref), { color: colors.actuator, width: 4 }),
        Object.assign(onPhase(streams.setpoint.series[joint], ref), { color: colors.setpoint, width: 1.5 }),
        Object.assign(onPhase(streams.leg.series[joint], ref), { color: colors.leg, dash: [2, 3] }),
      ],
    });
    $('training-cycle').textContent = `(cycle ${ref.cycle}, ${ref.duration.toFixed(2)} s)`;
  }

  function drawAll() {
    const ahead = connection.state === 'connected'
      ? Math.min((performance.now() - latestFrameAt) / 1000, 0.25) : 0;
    const now = latestFrameT === null ? 0 : latestFrameT + ahead;
    const xmin = now - WINDOW_S, xmax = now;
    const waiting = connection.state === 'connected' ? 'waiting for samples' : 'not connected';
    drawChart($('chart-arm'), {
      xmin, xmax, xTicks: timeTicks, empty: `arm: ${waiting}`,
      lines: [line(streams.arm.series.shoulder, colors.shoulder), line(streams.arm.series.elbow, colors.elbow)],
    });
    for (const joint of ['hip', 'knee']) {
      drawChart($(`chart-${joint}`), {
        xmin, xmax, xTicks: timeTicks, empty: `${joint}: ${waiting}`,
        // The actuator wide and under the setpoint: where it follows, both stay visible.
        lines: [line(streams.actuator.series[joint], colors.actuator, { width: 4 }),
                line(streams.setpoint.series[joint], colors.setpoint, { width: 1.5 }),
                line(streams.leg.series[joint], colors.leg, { dash: [2, 3] })],
      });
      drawTraining($(`chart-train-${joint}`), joint, now);
    }
  }

  let lastDraw = -Infinity;
  function animate(ts) {
    requestAnimationFrame(animate);
    if (ts - lastDraw < MIN_DRAW_MS) return;
    // While frames come the window scrolls every redraw; otherwise only a change redraws.
    const scrolling = connection.state === 'connected' && performance.now() - latestFrameAt < 500;
    if (!dirty && !scrolling) return;
    lastDraw = ts;
    dirty = false;
    drawAll();
  }

  // ---------------------------------------------------------------- status panels
  const ACTUATOR_STATES = ['inactive', 'holding', 'ramping_in', 'tracking', 'stopping', 'stopped', 'ramping_out'];
  const text = (v) => (v === null || v === undefined || v === '' ? '–' : String(v));
  let lastActuator = null, lastActuatorAt = 0, lastStatusAt = 0, requiresToken = true;

  function showActuator(a) {
    const panel = $('actuator-panel');
    const known = connection.state === 'connected' && a;
    const state = known ? String(a.state) : 'unknown';
    panel.className = `actuator-panel state-${ACTUATOR_STATES.includes(state) ? state : 'unknown'}`;
    if (!a) {
      $('actuator-state').textContent = connection.state === 'connected' ? 'no actuator' : 'unknown';
      $('actuator-cause').textContent = '';
      $('actuator-detail').textContent = connection.state === 'connected'
        ? 'no actuator bridge seen on the rig' : 'console not connected';
      for (const id of ['actuator-estop', 'actuator-stops', 'actuator-rearm', 'actuator-limited'])
        $(id).textContent = '–';
      return;
    }
    if (!known) {
      const ago = Math.round((performance.now() - lastActuatorAt) / 1000);
      $('actuator-state').textContent = 'unknown';
      $('actuator-cause').textContent = '';
      $('actuator-detail').textContent = `console not connected; last seen ${a.state.replace(/_/g, ' ')} ${ago} s ago`;
      return;
    }
    $('actuator-state').textContent = state.replace(/_/g, ' ');
    const cause = a.cause && a.cause !== 'none' ? a.cause : '';
    $('actuator-cause').textContent = cause ? `cause: ${cause.replace(/_/g, ' ')}` : '';
    $('actuator-detail').textContent = a.detail || '';
    $('actuator-estop').textContent = a.estop_latched ? 'YES' : 'no';
    $('actuator-stops').textContent = text(a.stops);
    // Before any re-arm the bridge reports "not accepted" with no reason: nothing to show yet.
    const rearmSeen = a.last_rearm_accepted === true || (a.last_rearm_accepted === false && a.last_rearm_reason);
    $('actuator-rearm').textContent = !rearmSeen
      ? '–' : `${a.last_rearm_accepted ? 'accepted' : 'refused'}${a.last_rearm_reason ? ': ' + a.last_rearm_reason : ''}`;
    const lim = Array.isArray(a.limited) ? a.limited : [];
    const limName = (b) => (!b ? 'no' : [b & 1 ? 'position' : '', b & 2 ? 'dynamics' : ''].filter(Boolean).join('+'));
    $('actuator-limited').textContent = lim.length === 2 ? `${limName(lim[0])}, ${limName(lim[1])}` : '–';
  }

  function showMapper(m) {
    $('mapper-missing').classList.toggle('hidden', !!m);
    $('mapper-mode').textContent = text(m && m.mode);
    $('mapper-accepted').textContent = text(m && m.cycles_accepted);
    $('mapper-rejected').textContent = text(m && m.cycles_rejected);
    $('mapper-ooc').textContent = text(m && m.out_of_calibration);
  }

  let shownModel = null;
  function showCalibration(c) {
    $('calibration-missing').classList.toggle('hidden', !!c);
    $('calibration-node').textContent = text(c && c.state);
    $('calibration-session').textContent = text(c && c.session);
    $('calibration-trials').textContent = text(c && c.trials);
    $('calibration-cycles').textContent = text(c && c.cycles);
    $('calibration-samples').textContent = text(c && c.samples);
    const model = c && c.model ? c.model : null;
    const key = model ? JSON.stringify(model) : null;
    if (key === shownModel) return;
    shownModel = key;
    const body = $('table1').querySelector('tbody');
    body.textContent = '';
    if (!model) { $('model-info').textContent = 'no model yet'; return; }
    $('model-info').textContent = `created ${text(model.created_utc)} · sha256 ${text(model.sha256).slice(0, 16)}…`;
    for (const row of Array.isArray(model.table1) ? model.table1 : []) {
      const tr = document.createElement('tr');
      const name = document.createElement('td');
      const value = document.createElement('td');
      name.textContent = text(row.name);
      const num = (v) => (Math.abs(v) < 0.005 ? 0 : v).toFixed(2);  // degrees to a hundredth
      value.textContent = typeof row.value !== 'number' ? text(row.value)
        : `${num(row.value)}°${typeof row.std === 'number' ? ` ± ${num(row.std)}°` : ''}`;
      tr.append(name, value);
      body.append(tr);
    }
  }

  function showNodes(nodes) {
    const body = $('nodes').querySelector('tbody');
    body.textContent = '';
    const list = Array.isArray(nodes) ? nodes : [];
    if (!list.length) {
      const tr = document.createElement('tr');
      const td = document.createElement('td');
      td.colSpan = 5; td.className = 'missing'; td.textContent = 'no node seen yet';
      tr.append(td); body.append(tr);
    }
    for (const n of list) {
      const tr = document.createElement('tr');
      const cells = [n.name, n.state, n.level,
                     typeof n.age_s === 'number' ? `${n.age_s.toFixed(1)} s` : '–', n.message];
      cells.forEach((v, i) => {
        const td = document.createElement('td');
        td.textContent = text(v);
        if (i === 2) td.className = `level-${String(n.level).toUpperCase()}`;
        if (i === 3) td.className = 'age';
        tr.append(td);
      });
      body.append(tr);
    }
    // The lifecycle form's node list follows the rig, keeping the operator's choice.
    const select = $('lifecycle-node');
    const chosen = select.value;
    const names = list.map((n) => String(n.name));
    if (names.join('\n') !== Array.from(select.options, (o) => o.value).join('\n')) {
      select.textContent = '';
      for (const name of names) select.append(new Option(name, name, false, name === chosen));
    }
  }

  function takeStatus(s) {
    lastStatusAt = performance.now();
    if (s.actuator) { lastActuator = s.actuator; lastActuatorAt = performance.now(); } else lastActuator = null;
    showActuator(lastActuator);
    showMapper(s.mapper || null);
    showCalibration(s.calibration || null);
    showNodes(s.nodes);
    // The calibration node's own message says how the last session ended (a failed fit says why).
    const calib = (Array.isArray(s.nodes) ? s.nodes : []).find((n) => n.name === 'calibration');
    const message = $('calibration-message');
    message.textContent = calib && calib.message ? calib.message : '';
    message.className = `node-message${calib ? ` level-${String(calib.level).toUpperCase()}` : ''}`;
    hello.clients = s.clients;
    showRigInfo();
  }

  const hello = { version: null, domain: null, clients: null };
  function showRigInfo() {
    const parts = [];
    if (hello.version) parts.push(`console ${hello.version}`);
    if (hello.domain !== null && hello.domain !== undefined) parts.push(`DDS domain ${hello.domain}`);
    if (typeof hello.clients === 'number') parts.push(`${hello.clients} client${hello.clients === 1 ? '' : 's'}`);
    if (thinnedFrames) parts.push(`${thinnedFrames} frames thinned`);
    $('rig-info').textContent = parts.join(' · ');
  }

  // ---------------------------------------------------------------- connection
  const connection = { state: 'connecting', socket: null, backoffMs: 500, lastMessageAt: 0, retryAt: 0 };

  function showConnection() {
    const el = $('connection');
    el.className = `connection ${connection.state}`;
    if (connection.state === 'connected') {
      const silent = (performance.now() - Math.max(lastStatusAt, connection.openedAt)) / 1000;
      el.textContent = silent > STATUS_STALE_S ? `connected, no status for ${Math.round(silent)} s` : 'connected';
    } else if (connection.state === 'disconnected') {
      const wait = Math.max(0, Math.ceil((connection.retryAt - performance.now()) / 1000));
      el.textContent = `DISCONNECTED — retrying${wait ? ` in ${wait} s` : '…'}`;
    } else {
      el.textContent = 'connecting…';
    }
  }

  function connect() {
    connection.state = 'connecting';
    showConnection();
    const url = `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/`;
    let ws;
    try {
      ws = new WebSocket(url, SUBPROTOCOL);
    } catch (e) {
      scheduleReconnect();
      return;
    }
    connection.socket = ws;
    ws.onopen = () => {
      // Nothing is sent here: a reconnect must not repeat or start anything.
      connection.state = 'connected';
      connection.openedAt = performance.now();
      connection.lastMessageAt = performance.now();
      connection.backoffMs = 500;
      showConnection();
      showActuator(lastActuator);
    };
    ws.onmessage = (ev) => {
      connection.lastMessageAt = performance.now();
      let m;
      try {
        m = JSON.parse(ev.data);
      } catch (e) {
        logLine('error', `console sent a frame that is not JSON: ${String(ev.data).slice(0, 80)}`);
        return;
      }
      switch (m.op) {
        case 'hello':
          hello.version = m.version; hello.domain = m.domain;
          requiresToken = m.control_requires_token !== false;
          // A new console (or a restarted one) has its own clock: re-align every stream.
          for (const s of Object.values(streams)) {
            s.clock.reset();
            for (const series of Object.values(s.series)) series.clear();
          }
          references.length = 0;
          latestFrameT = null;
          showRigInfo();
          break;
        case 'frame': takeFrame(m); break;
        case 'reference': takeReference(m); break;
        case 'status': takeStatus(m); break;
        case 'result': takeResult(m); break;
        default: break;  // a newer server's op: ignored
      }
    };
    ws.onclose = () => {
      if (connection.socket !== ws) return;
      connection.socket = null;
      failPending('connection lost before the console answered; check the actuator state');
      scheduleReconnect();
      showActuator(lastActuator);
      dirty = true;
    };
    ws.onerror = () => {};  // onclose follows and reconnects
  }

  function scheduleReconnect() {
    connection.state = 'disconnected';
    connection.retryAt = performance.now() + connection.backoffMs;
    setTimeout(connect, connection.backoffMs);
    connection.backoffMs = Math.min(connection.backoffMs * 2, 5000);
    showConnection();
  }

  setInterval(() => {
    showConnection();
    if (connection.state === 'connected' && performance.now() - connection.lastMessageAt > SILENT_RECONNECT_S * 1000) {
      connection.socket.close();  // a half-open socket: onclose reconnects
    }
    if (connection.state !== 'connected') showActuator(lastActuator);
  }, 500);

  // ---------------------------------------------------------------- commands
  let nextId = 1;
  const pending = new Map();  // id -> {entry, resultEl, label, timer}

  function logLine(cls, message) {
    const li = document.createElement('li');
    li.className = cls;
    li.textContent = `${new Date().toLocaleTimeString()} ${message}`;
    const log = $('command-log');
    log.prepend(li);
    while (log.children.length > 30) log.lastChild.remove();
    return li;
  }

  function showResult(el, cls, message) {
    if (!el) return;
    el.className = `result ${cls}`;
    el.textContent = message;
  }

  function settle(id, ok, message) {
    const p = pending.get(id);
    if (!p) return;
    pending.delete(id);
    clearTimeout(p.timer);
    const line = `${p.label}: ${message}`;
    p.entry.className = ok ? 'ok' : 'error';
    p.entry.textContent = `${new Date().toLocaleTimeString()} ${line}`;
    showResult(p.resultEl, ok ? 'ok' : 'error', line);
  }

  function takeResult(m) {
    if (!pending.has(m.id)) return;
    settle(m.id, !!m.ok, m.ok ? (pending.get(m.id).okText || 'ok') : `refused: ${m.error || 'no reason given'}`);
  }

  function failPending(why) {
    for (const id of Array.from(pending.keys())) settle(id, false, why);
  }

  // Sends one command the operator asked for; its `result` (or why it was not sent) is shown in `resultEl`
  // and the log.
  function command(label, action, extra, resultEl, { needsToken, okText }) {
    const ws = connection.socket;
    if (!ws || ws.readyState !== WebSocket.OPEN) {
      const why = `${label}: NOT SENT, the console is not connected`;
      logLine('error', why);
      showResult(resultEl, 'error', why);
      return false;
    }
    const token = $('token').value;
    if (needsToken && requiresToken && !token) {
      const why = `${label}: not sent, enter the operator token first`;
      logLine('error', why);
      showResult(resultEl, 'error', why);
      $('token').focus();
      return false;
    }
    const id = nextId++;
    const msg = Object.assign({ op: 'command', id, action }, extra, { token: needsToken ? token : '' });
    const entry = logLine('pending', `${label}: sent, waiting for the console…`);
    showResult(resultEl, 'pending', `${label}: sent…`);
    pending.set(id, {
      entry, resultEl, label, okText,
      timer: setTimeout(() => settle(id, false, `no answer within ${RESULT_TIMEOUT_MS / 1000} s`), RESULT_TIMEOUT_MS),
    });
    try {
      ws.send(JSON.stringify(msg));
    } catch (e) {
      settle(id, false, `not sent: ${e.message}`);
      return false;
    }
    return true;
  }

  // The E-stop acts on the press (pointerdown), not the release, and again on click for the keyboard and
  // assistive technology; a second E-stop within the same gesture is skipped (it would change nothing).
  let lastEstopAt = -Infinity;
  function estop(how) {
    const t = performance.now();
    if (t - lastEstopAt < 400) return;
    lastEstopAt = t;
    command(`E-stop (${how})`, 'estop', {}, $('estop-result'),
            { needsToken: false, okText: 'sent; the actuator confirms on its state' });
  }

  function wireControls() {
    const estopButton = $('estop');
    estopButton.addEventListener('pointerdown', (e) => { if (e.button === 0) estop('button'); });
    estopButton.addEventListener('click', () => estop('button'));

    // Space is the E-stop key everywhere but in a text field. It is taken in the capture phase, keydown and
    // keyup both, so that it never also activates the focused button (Space on a focused Re-arm must not
    // re-arm). No key re-arms.
    const typing = (t) => t && (t.isContentEditable || t.tagName === 'TEXTAREA' ||
      (t.tagName === 'INPUT' && !['button', 'submit', 'reset', 'checkbox', 'radio'].includes(t.type)));
    const isSpace = (e) => e.code === 'Space' || e.key === ' ';
    document.addEventListener('keydown', (e) => {
      if (!isSpace(e) || typing(e.target)) return;
      e.preventDefault();
      e.stopPropagation();
      if (!e.repeat) estop('Space key');
    }, true);
    document.addEventListener('keyup', (e) => {
      if (!isSpace(e) || typing(e.target)) return;
      e.preventDefault();
      e.stopPropagation();
    }, true);

    // A control button gives up the focus once used, so a stray Enter does not repeat it.
    const once = (id, fn) => $(id).addEventListener('click', (e) => { e.currentTarget.blur(); fn(); });
    once('rearm', () => command('Re-arm', 'rearm', {}, $('rearm-result'),
                                { needsToken: true, okText: 'sent; see the actuator state for the bridge\'s answer' }));
    once('session-start', () => command('Start calibration session', 'session_start', {}, $('session-result'),
                                        { needsToken: true }));
    once('session-stop', () => command('Stop session and fit', 'session_stop', {}, $('session-result'),
                                       { needsToken: true }));
    $('lifecycle-form').addEventListener('submit', (e) => {
      e.preventDefault();
      $('lifecycle-send').blur();
      const node = $('lifecycle-node').value, transition = $('lifecycle-transition').value;
      if (!node) {
        showResult($('lifecycle-result'), 'error', 'Lifecycle: no node to send to');
        return;
      }
      command(`Lifecycle ${transition} ${node}`, 'lifecycle', { node, transition }, $('lifecycle-result'),
              { needsToken: true });
    });

    // The token: from the URL fragment (then removed from the address bar) or typed; this tab only.
    // A link opened in this tab again (only its fragment changes) reloads nothing: hashchange.
    const tokenField = $('token');
    const tokenFromUrl = () => {
      const fromUrl = new URLSearchParams(location.hash.replace(/^#/, '')).get('token');
      if (fromUrl === null) return;
      sessionStorage.setItem(TOKEN_KEY, fromUrl);
      tokenField.value = fromUrl;
      history.replaceState(null, '', location.pathname + location.search);
    };
    tokenField.value = sessionStorage.getItem(TOKEN_KEY) || '';
    tokenFromUrl();
    window.addEventListener('hashchange', tokenFromUrl);
    tokenField.addEventListener('input', () => sessionStorage.setItem(TOKEN_KEY, tokenField.value));
  }

  wireControls();
  showActuator(null);
  showMapper(null);
  showCalibration(null);
  window.addEventListener('resize', () => { dirty = true; });
  connect();
  requestAnimationFrame(animate);
})();
