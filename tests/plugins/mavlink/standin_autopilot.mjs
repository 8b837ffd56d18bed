// A stand-in PX4 for the whole-flight test, on node-mavlink (not our codec): it flies a
// simple vehicle from the setpoints Kestrel sends and streams ODOMETRY + HEARTBEAT back,
// like PX4's offboard link, all on 127.0.0.1.
//
//   node standin_autopilot.mjs NODE_DIR --scene FILE --kestrel-port P --result FILE
//        [--rate-hz 100] [--timeout-s 40] [--radius-m 0.1]
//        [--silent-at-s T --brake-within-ms MS] [--restart-at-s T] [--garbage-at-s T]
//
// Vehicle: PX4's cascade in miniature. SET_POSITION_TARGET_LOCAL_NED fields not masked
// out combine as a = a_ff + Kv (v_sp + Kp (p_sp - p) - v), the acceleration follows with
// a 50 ms lag (|a_xy| <= 12, |a_z| <= 8 m/s^2), yaw follows the yaw setpoint (tau 0.1 s).
// No setpoint for 0.5 s (PX4 COM_OF_LOSS_T): it brakes to a stop on its own.
// The scene's cylinders are read from the scene file; the test FAILS (exit 1) if the
// vehicle's sphere ever comes within the radius of one, or of the ground.
// SET_ATTITUDE_TARGET (Kestrel's attitude output mode) is flown as thrust along the body
// axis (thrust / --hover-thrust * g) minus gravity, with the same acceleration lag.
// Modes (T counts from Kestrel's first setpoint): --silent-at-s stops sending at T (still
// listening) and requires a brake
// setpoint (velocity 0, position and acceleration masked) within --brake-within-ms of its
// last message; --restart-at-s goes silent 300 ms, then comes back from a new socket with
// sequence numbers and boot time from zero (a rebooted autopilot); --garbage-at-s floods
// the link with junk and truncated frames for 1 s, and every 100 ms of it sends one
// well-formed ODOMETRY with NaN in its position (Kestrel must drop and count it).
// Latency, measured here on the stand-in's own clock: each setpoint's time_boot_ms names
// the state it was made from (Kestrel echoes that state's ODOMETRY time_usec / 1000), so
// state -> setpoint is the receive time of the setpoint (the datagram's arrival) minus the
// send time of that state. Brake setpoints (position mode: velocity 0, position and
// acceleration masked) are not made from a plan and are left out.
// It ends when Kestrel has been quiet for 1.5 s after flying (or at --timeout-s) and
// writes a JSON result.
import { createRequire } from 'node:module';
import { createSocket } from 'node:dgram';
import { readFileSync, writeFileSync } from 'node:fs';
import { join, resolve } from 'node:path';

const nodeDir = process.argv[2];
const require = createRequire(resolve(nodeDir, 'package.json'));
const { minimal, common, MavLinkProtocolV2, MavLinkPacketSplitter, MavLinkPacketParser } =
  require('node-mavlink');

const args = {};
for (let i = 3; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
const num = (k, d) => (args[k] === undefined ? d : Number(args[k]));
const kestrelPort = num('kestrel-port');
const rateHz = num('rate-hz', 100);
const timeoutS = num('timeout-s', 40);
const radius = num('radius-m', 0.1);
const silentAt = num('silent-at-s', -1);
const brakeWithinMs = num('brake-within-ms', 250);
const restartAt = num('restart-at-s', -1);
const garbageAt = num('garbage-at-s', -1);

// ---- the scene (cylinders only: what `kestrel scene forest` writes) ---------------------
const sceneText = readFileSync(args.scene, 'utf8');
const vec = (key) => {
  const m = sceneText.match(new RegExp('^' + key + ':\\s*\\[([^\\]]*)\\]', 'm'));
  if (!m) throw new Error(`${args.scene}: no ${key}`);
  return m[1].split(',').map(Number);
};
const start = vec('start');
const goal = vec('goal');
const startYaw = Number((sceneText.match(/^start_yaw_rad:\s*([-0-9.e]+)/m) || [0, 0])[1]);
const cylinders = [];
for (const line of sceneText.split('\n')) {
  if (!/^\s*-\s*\{type:/.test(line)) continue;
  const m = line.match(/type:\s*cylinder.*center:\s*\[([^\]]*)\].*radius:\s*([-0-9.e]+).*height:\s*([-0-9.e]+)/);
  if (!m) throw new Error(`the stand-in reads only cylinders: ${line.trim()}`);
  const [x, y, z] = m[1].split(',').map(Number);
  cylinders.push({ x, y, z, r: Number(m[2]), h: Number(m[3]) });
}
function clearance(pEnu) {
  let best = pEnu[2] - radius;  // the ground
  for (const c of cylinders) {
    const dz = Math.abs(pEnu[2] - c.z) - c.h / 2;
    const dxy = Math.hypot(pEnu[0] - c.x, pEnu[1] - c.y) - c.r;
    const d = dz > 0 ? Math.hypot(Math.max(dxy, 0), dz) : dxy;
    best = Math.min(best, d - radius);
  }
  return best;
}

// ---- the vehicle, in NED ------------------------------------------------------------------
const p = [start[1], start[0], -start[2]];
const v = [0, 0, 0];
const a = [0, 0, 0];
let yaw = Math.PI / 2 - startYaw;
let sp = null;        // the newest setpoint
let spTime = -1e9;    // when it arrived (s)
const kp = 1.0, kvXY = 2.0, kvZ = 4.0, tauA = 0.05, tauYaw = 0.1;
let att = null;       // the newest SET_ATTITUDE_TARGET (attitude mode)
let attTime = -1e9;
const hoverThrust = num('hover-thrust', 0.345);
function step(dt, now) {
  let target = [0, 0, 0];
  let yawSp = yaw;
  const fresh = sp && now - spTime < 0.5;
  if (att && now - attTime < 0.5) {
    // Attitude mode: thrust along the body's -z (FRD) with magnitude thrust / hover * g,
    // minus gravity; the acceleration follows with the same lag.
    const [w, x, y, z] = att.q;
    const bodyZ = [2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)];
    const thrust = (att.thrust / hoverThrust) * 9.81;
    for (let i = 0; i < 3; i++) target[i] = -thrust * bodyZ[i] + (i === 2 ? 9.81 : 0);
    yawSp = Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  } else if (!fresh) {
    for (let i = 0; i < 3; i++) target[i] = -(i < 2 ? kvXY : kvZ) * v[i];  // failsafe: stop
  } else {
    const m = sp.typeMask;
    const usePos = (m & 0x7) === 0, useVel = (m & 0x38) === 0, useAcc = (m & 0x1c0) === 0;
    const pSp = [sp.x, sp.y, sp.z], vSp = [sp.vx, sp.vy, sp.vz], aSp = [sp.afx, sp.afy, sp.afz];
    for (let i = 0; i < 3; i++) {
      const kv = i < 2 ? kvXY : kvZ;
      let vt = useVel ? vSp[i] : 0;
      if (usePos) vt += kp * (pSp[i] - p[i]);
      target[i] = (useAcc ? aSp[i] : 0) + (usePos || useVel ? kv * (vt - v[i]) : 0);
    }
    if ((m & 0x400) === 0) yawSp = sp.yaw;
  }
  const axy = Math.hypot(target[0], target[1]);
  if (axy > 12) { target[0] *= 12 / axy; target[1] *= 12 / axy; }
  target[2] = Math.max(-8, Math.min(8, target[2]));
  for (let i = 0; i < 3; i++) {
    a[i] += (target[i] - a[i]) * dt / tauA;
    v[i] += a[i] * dt;
    p[i] += v[i] * dt;
  }
  let dy = yawSp - yaw;
  dy = Math.atan2(Math.sin(dy), Math.cos(dy));
  yaw += dy * dt / tauYaw;
}

// ---- the link -----------------------------------------------------------------------------
const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
let protocol = new MavLinkProtocolV2(1, 1);
let seq = 0;
let bootT0 = 0;  // boot time origin (s)
let socket = null;
const result = { setpoints: 0, brakes: 0, heartbeats_from_kestrel: 0, min_clearance_m: 1e9,
                 collision: false, reached_within_m: null, brake_after_silence_ms: null,
                 restarted: false, garbage_bytes: 0, nan_states_sent: 0, other_messages: [],
                 failures: [],
                 latency_state_to_setpoint_ms: null };
const stateSentAt = new Map();  // ODOMETRY time_usec / 1000 (ms since our boot) -> send time (s)
const latencies = [];           // ms
let datagramAt = 0;             // arrival of the datagram being parsed (s)

function send(buf) { if (socket) socket.send(buf, kestrelPort, '127.0.0.1'); }
function sendMessage(msg) { send(protocol.serialize(msg, seq++ & 0xff)); }

function heartbeat() {
  const hb = new minimal.Heartbeat();
  hb.type = 2;           // MAV_TYPE_QUADROTOR
  hb.autopilot = 12;     // MAV_AUTOPILOT_PX4
  hb.baseMode = 0x80 | 0x01;
  hb.customMode = 6 << 16;  // offboard: what the pilot switched to
  hb.systemStatus = 4;
  hb.mavlinkVersion = 3;
  sendMessage(hb);
}
function odometry(now) {
  const o = new common.Odometry();
  o.timeUsec = BigInt(Math.round((now - bootT0) * 1e6));
  o.frameId = 1;        // MAV_FRAME_LOCAL_NED
  o.childFrameId = 12;  // MAV_FRAME_BODY_FRD: the velocity in the body frame, as PX4 sends it
  o.x = p[0]; o.y = p[1]; o.z = p[2];
  const c = Math.cos(yaw / 2), s = Math.sin(yaw / 2);
  o.q = [c, 0, 0, s];   // level, yawed
  const cy = Math.cos(yaw), sy = Math.sin(yaw);
  o.vx = cy * v[0] + sy * v[1];
  o.vy = -sy * v[0] + cy * v[1];
  o.vz = v[2];
  o.rollspeed = 0; o.pitchspeed = 0; o.yawspeed = 0;
  o.poseCovariance = Array(21).fill(0); o.poseCovariance[0] = NaN;
  o.velocityCovariance = Array(21).fill(0); o.velocityCovariance[0] = NaN;
  o.resetCounter = 0; o.estimatorType = 0; o.quality = 100;
  const stamp = Number(o.timeUsec / 1000n);  // what Kestrel echoes (time_usec / 1000)
  stateSentAt.set(stamp, clock());
  if (stateSentAt.size > 500) stateSentAt.delete(stateSentAt.keys().next().value);
  sendMessage(o);
}
function latencyOf(timeBootMs) {  // the state this setpoint was made from, if it is ours
  if (timeBootMs === 0 || !stateSentAt.has(timeBootMs)) return;
  latencies.push((datagramAt - stateSentAt.get(timeBootMs)) * 1000);
}

let lastRx = -1;
let silentSince = -1;
function openSocket() {
  socket = createSocket('udp4');
  socket.bind(0, '127.0.0.1');
  const splitter = new MavLinkPacketSplitter();
  const parser = new MavLinkPacketParser();
  splitter.pipe(parser);
  parser.on('data', (packet) => {
    const clazz = REGISTRY[packet.header.msgid];
    if (!clazz) return;
    const data = packet.protocol.data(packet.payload, clazz);
    const now = clock();
    lastRx = now;
    if (packet.header.msgid === 84) {
      sp = data; spTime = now;
      result.setpoints++;
      const brake = (data.typeMask & 0x7) === 0x7 && (data.typeMask & 0x1c0) === 0x1c0 &&
                    data.vx === 0 && data.vy === 0 && data.vz === 0;
      if (brake) result.brakes++;
      else latencyOf(data.timeBootMs);
      if (brake && silentSince >= 0 && result.brake_after_silence_ms === null)
        result.brake_after_silence_ms = (now - silentSince) * 1000;
    } else if (packet.header.msgid === 82) {
      att = data; attTime = now;
      result.setpoints++;
      latencyOf(data.timeBootMs);
    } else if (packet.header.msgid === 0) {
      result.heartbeats_from_kestrel++;
    } else if (!result.other_messages.includes(packet.header.msgid)) {
      result.other_messages.push(packet.header.msgid);  // Kestrel must not arm or switch modes
    }
  });
  socket.on('message', (buf) => { datagramAt = clock(); splitter.write(buf); });
}

const t0 = process.hrtime.bigint();
const clock = () => Number(process.hrtime.bigint() - t0) * 1e-9;

openSocket();
let simT = 0;
let nextHeartbeat = 0;
let flying = false;
let flyingSince = -1;  // when the first setpoint came (s)
let done = false;
let restartState = 0;  // 0 before, 1 silent, 2 back
let garbageSeed = 99;
function garbage() {
  const junk = Buffer.alloc(400);
  for (let i = 0; i < junk.length; i++) {
    garbageSeed = (garbageSeed * 1103515245 + 12345) >>> 0;
    junk[i] = i % 40 === 0 ? 0xfd : garbageSeed >>> 24;
  }
  send(junk);
  const o = new common.Odometry();
  const cut = protocol.serialize(o, 0).subarray(0, 30);  // a truncated frame
  send(cut);
  result.garbage_bytes += junk.length + cut.length;
}
let nextNan = 0;
function nanOdometry(now) {
  if (now < nextNan) return;
  nextNan = now + 0.1;
  const o = new common.Odometry();
  o.timeUsec = BigInt(Math.round((now - bootT0) * 1e6));
  o.frameId = 1; o.childFrameId = 12;
  o.x = NaN; o.y = p[1]; o.z = p[2];
  o.q = [1, 0, 0, 0];
  o.poseCovariance = Array(21).fill(0); o.velocityCovariance = Array(21).fill(0);
  sendMessage(o);
  result.nan_states_sent++;
}

function finish() {
  if (done) return;
  done = true;
  const d = Math.hypot(p[1] - goal[0], p[0] - goal[1], -p[2] - goal[2]);
  result.reached_within_m = d;
  result.final_position_enu = [p[1], p[0], -p[2]];
  if (result.collision) result.failures.push('the vehicle hit an obstacle');
  if (result.other_messages.length > 0) result.failures.push(`Kestrel sent messages ${result.other_messages} (only HEARTBEAT and setpoints allowed)`);
  if (latencies.length > 0) {
    const l = [...latencies].sort((x, y) => x - y);
    const at = (q) => l[Math.min(l.length - 1, Math.ceil(q * l.length) - 1)];
    result.latency_state_to_setpoint_ms = { samples: l.length, median: at(0.5), p90: at(0.9),
                                            p99: at(0.99), max: l[l.length - 1] };
    result.latency_samples_ms = latencies.map((x) => Math.round(x * 1000) / 1000);
  }
  if (silentAt >= 0 && (result.brake_after_silence_ms === null || result.brake_after_silence_ms > brakeWithinMs))
    result.failures.push(`no brake setpoint within ${brakeWithinMs} ms of going silent (got ${result.brake_after_silence_ms})`);
  writeFileSync(args.result, JSON.stringify(result, null, 1));
  console.log('stand-in: ' + JSON.stringify(result));
  try { socket.close(); } catch (e) { /* closed */ }
  process.exit(result.failures.length > 0 ? 1 : 0);
}

const dt = 0.002;
const period = 1 / rateHz;
let nextStream = 0;
setInterval(() => {
  const now = clock();
  while (simT < now) {  // integrate in 2 ms steps up to the wall clock
    step(dt, simT);
    simT += dt;
    const pEnu = [p[1], p[0], -p[2]];
    const c = clearance(pEnu);
    if (c < result.min_clearance_m) result.min_clearance_m = c;
    if (c < 0 && !result.collision) {
      result.collision = true;
      result.collision_at_enu = pEnu;
    }
  }
  if (result.setpoints > 0 && !flying) { flying = true; flyingSince = now; }
  // The fault modes' times count from Kestrel's first setpoint (its start-up time varies).
  const sinceFlying = flying ? now - flyingSince : -1;
  const silent = silentAt >= 0 && flying && sinceFlying >= silentAt;
  if (silent && silentSince < 0) silentSince = now;
  if (restartAt >= 0 && restartState === 0 && flying && sinceFlying >= restartAt) {
    restartState = 1;
    socket.close(); socket = null;  // the autopilot process dies
    setTimeout(() => {              // ... and a new one boots: new socket, sequence, boot time
      protocol = new MavLinkProtocolV2(1, 1);
      seq = 0;
      bootT0 = clock();
      stateSentAt.clear();  // the new boot's stamps start from zero again
      openSocket();
      restartState = 2;
      result.restarted = true;
    }, 300);
  }
  if (!silent && socket) {
    if (now >= nextStream) {
      odometry(now);
      // A steady rateHz on the 2 ms tick (never behind by more than one period).
      nextStream += period;
      if (nextStream <= now) nextStream = now + period;
    }
    if (now >= nextHeartbeat) { heartbeat(); nextHeartbeat = now + 1.0; }
    if (garbageAt >= 0 && flying && sinceFlying >= garbageAt && sinceFlying < garbageAt + 1) {
      garbage();
      nanOdometry(now);
    }
  }
  if (now > timeoutS) finish();
  if (flying && lastRx >= 0 && now - lastRx > 1.5) finish();
  if (silent && silentSince >= 0 && now - silentSince > 1.5) finish();
}, 2);
process.on('SIGTERM', finish);
