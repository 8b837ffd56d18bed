// Renders the 3-D content of a `kestrel export RUN --format mcap` file, read back with
// @mcap/core (tests/node), into a PNG without Foxglove or a display: what Foxglove's 3D
// panel shows of the run, from the MCAP alone (docs/logs.md, "A run in 3D, headless").
//
//   node tools/mcap_picture.mjs RUN.mcap OUT.png [T_S]
//
// Top: the whole run from above (x right, y up): the /scene cylinders, the /tf path, every
// /points/obstacles point of every frame (dark above 0.2 m, faint on the ground; darker
// where frames agree) and the
// /points/edges points (orange), the vehicle at T_S (red). Bottom: a chase view at T_S
// (default: the middle of the run), z-buffered: the ground as a 1 m checkerboard, the
// cylinders shaded, the frame's obstacle points coloured by distance (near yellow, far
// violet) and its edge points (orange), the newest /horizons plan (green), the path flown
// so far (blue), the vehicle (red). Only our own schemas' fields are read; no text is drawn.
import { createRequire } from "node:module";
import { readFileSync, writeFileSync } from "node:fs";
import { deflateSync } from "node:zlib";
import { fileURLToPath } from "node:url";
import path from "node:path";

const here = path.dirname(fileURLToPath(import.meta.url));
const require = createRequire(path.join(here, "../tests/node/package.json"));
let McapStreamReader;
try {
  ({ McapStreamReader } = require("@mcap/core"));
} catch (e) {
  console.error(`@mcap/core is not installed (run \`make node-deps\`): ${e.message}`);
  process.exit(77);
}
const [file, out, tArg] = process.argv.slice(2);
if (!file || !out) {
  console.error("usage: node tools/mcap_picture.mjs RUN.mcap OUT.png [T_S]");
  process.exit(2);
}

// ---- read the MCAP ----------------------------------------------------------------------
const stream = new McapStreamReader({ validateCrcs: true });
stream.append(new Uint8Array(readFileSync(file)));
const topics = new Map();
const byTopic = {};
for (let r; (r = stream.nextRecord()); ) {
  if (r.type === "Channel") topics.set(r.id, r.topic);
  if (r.type !== "Message") continue;
  const topic = topics.get(r.channelId);
  (byTopic[topic] ??= []).push({ t: Number(r.logTime) * 1e-9, v: JSON.parse(new TextDecoder().decode(r.data)) });
}
const floats = (b64) => {
  const buf = Buffer.from(b64, "base64");
  return new Float32Array(buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.length));
};
const tf = (byTopic["/tf"] ?? []).filter((m) => m.v.child_frame_id === "body");
if (!tf.length) {
  console.error(`${file}: no world -> body /tf`);
  process.exit(1);
}
const track = tf.map((m) => ({ t: m.t, p: [m.v.translation.x, m.v.translation.y, m.v.translation.z] }));
const scene = byTopic["/scene"]?.[0]?.v;
const cylinders = [];
for (const e of scene?.entities ?? [])
  if (e.id === "obstacles")
    for (const c of e.cylinders) {
      const q = c.pose.orientation;
      // The cylinder's axis: its local z rotated by the pose.
      const axis = [2 * (q.x * q.z + q.w * q.y), 2 * (q.y * q.z - q.w * q.x), 1 - 2 * (q.x * q.x + q.y * q.y)];
      const p = c.pose.position;
      cylinders.push({ c: [p.x, p.y, p.z], axis, r: c.size.x / 2, h: c.size.z });
    }
const frames = (byTopic["/points/obstacles"] ?? []).map((m, i) => ({
  t: m.t,
  obstacles: floats(m.v.data),
  edges: floats(byTopic["/points/edges"][i].v.data),
}));
const horizons = (byTopic["/horizons"] ?? []).map((m) => ({
  t: m.t,
  points: m.v.entities[0].lines[0].points.map((p) => [p.x, p.y, p.z]),
}));
const T = tArg !== undefined ? Number(tArg) : (track[0].t + track.at(-1).t) / 2;
const at = (list, t) => {
  let best = null;
  for (const x of list) if (x.t <= t) best = x;
  return best;
};
const k = Math.max(0, track.findIndex((s) => s.t >= T));
const vehicle = track[k].p;

// ---- a raster with a depth buffer -------------------------------------------------------
const W = 1200, H1 = 420, H2 = 600, H = H1 + H2;
const rgb = new Uint8Array(W * H * 3).fill(255);
const depth = new Float32Array(W * H).fill(Infinity);
let yMin = 0, yMax = H1; // the panel being drawn
const put = (x, y, c, z = 0, a = 1) => {
  x = Math.round(x);
  y = Math.round(y);
  if (x < 0 || y < yMin || x >= W || y >= yMax) return;
  const i = y * W + x;
  if (z > depth[i]) return;
  if (a >= 1) depth[i] = z;
  for (let j = 0; j < 3; ++j) rgb[3 * i + j] = Math.round(rgb[3 * i + j] * (1 - a) + c[j] * a);
};
const dot = (x, y, c, z, r, a = 1) => {
  for (let dy = -r; dy <= r; ++dy) for (let dx = -r; dx <= r; ++dx) put(x + dx, y + dy, c, z, a);
};
const line = (a, b, c, r, draw) => {
  const n = Math.ceil(Math.hypot(b[0] - a[0], b[1] - a[1]) + 1);
  for (let i = 0; i <= n; ++i) {
    const s = i / n;
    draw(a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), c, a[2] + s * (b[2] - a[2]), r);
  }
};

// ---- top view ---------------------------------------------------------------------------
let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
for (const s of track) for (let j = 0; j < 2; ++j) { lo[j] = Math.min(lo[j], s.p[j]); hi[j] = Math.max(hi[j], s.p[j]); }
lo = [lo[0] - 6, lo[1] - 7];
hi = [hi[0] + 6, hi[1] + 7];
const scale = Math.min((W - 20) / (hi[0] - lo[0]), (H1 - 20) / (hi[1] - lo[1]));
const top = (x, y) => [10 + (x - lo[0]) * scale, H1 - 10 - (y - lo[1]) * scale, 0];
for (const f of frames)
  for (let i = 0; i < f.obstacles.length; i += 3) {
    const [x, y] = top(f.obstacles[i], f.obstacles[i + 1]);
    // Ground returns faint, returns off the ground (trunks) dark.
    if (f.obstacles[i + 2] > 0.2) dot(x, y, [40, 40, 40], 0, 1, 0.12);
    else put(x, y, [90, 90, 90], 0, 0.05);
  }
for (const f of frames)
  for (let i = 0; i < f.edges.length; i += 3) {
    const [x, y] = top(f.edges[i], f.edges[i + 1]);
    put(x, y, [240, 130, 20], 0, 0.25);
  }
for (const c of cylinders)
  for (let a = 0; a < 2 * Math.PI; a += 0.5 / (c.r * scale + 1)) {
    const [x, y] = top(c.c[0] + c.r * Math.cos(a), c.c[1] + c.r * Math.sin(a));
    dot(x, y, [110, 70, 30], 0, 1);
  }
for (let i = 1; i < track.length; ++i) line(top(...track[i - 1].p), top(...track[i].p), [30, 90, 220], 1, dot);
{
  const [x, y] = top(vehicle[0], vehicle[1]);
  dot(x, y, [220, 20, 20], 0, 4);
}
yMin = 0;
yMax = H;
for (let x = 0; x < W; ++x) put(x, H1, [0, 0, 0]);
depth.fill(Infinity);
yMin = H1 + 1;

// ---- chase view -------------------------------------------------------------------------
const ahead = track[Math.min(track.length - 1, k + 50)].p;
let fwd = [ahead[0] - vehicle[0], ahead[1] - vehicle[1], 0];
const fn = Math.hypot(fwd[0], fwd[1]) || 1;
fwd = [fwd[0] / fn, fwd[1] / fn, 0];
const eye = [vehicle[0] - 3 * fwd[0], vehicle[1] - 3 * fwd[1], vehicle[2] + 1.4];
const look = [vehicle[0] + 10 * fwd[0], vehicle[1] + 10 * fwd[1], vehicle[2] - 0.2];
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => { const n = Math.hypot(...a); return [a[0] / n, a[1] / n, a[2] / n]; };
const dot3 = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const zc = norm(sub(look, eye));
const xc = norm(cross(zc, [0, 0, 1]));
const yc = cross(zc, xc); // image down
const f = 620, cx = W / 2, cy = H1 + H2 / 2;
const project = (p) => {
  const d = sub(p, eye);
  const z = dot3(d, zc);
  if (z < 0.2) return null;
  return [cx + (f * dot3(d, xc)) / z, cy + (f * dot3(d, yc)) / z, z];
};
// Ground z = 0 (the scene's ground plane), a 1 m checkerboard fading with distance.
for (let y = H1 + 1; y < H; ++y)
  for (let x = 0; x < W; ++x) {
    const ray = [0, 1, 2].map((j) => zc[j] + ((x - cx) / f) * xc[j] + ((y - cy) / f) * yc[j]);
    if (ray[2] >= -1e-6) { put(x, y, [205, 222, 240], 1e9); continue; } // sky
    const s = -eye[2] / ray[2];
    const g = [eye[0] + s * ray[0], eye[1] + s * ray[1]];
    const check = (Math.floor(g[0]) + Math.floor(g[1])) & 1;
    const fade = Math.min(1, s / 60);
    const base = check ? 200 : 180;
    const v = base * (1 - fade) + 215 * fade;
    put(x, y, [v, v - 5, v - 20], s * dot3(ray, zc));
  }
// Cylinders: surface samples, Lambert-shaded, z-buffered.
const light = norm([-0.4, -0.6, 0.7]);
for (const c of cylinders) {
  const a = norm(c.axis);
  const u = norm(cross(a, Math.abs(a[2]) < 0.9 ? [0, 0, 1] : [1, 0, 0]));
  const v = cross(a, u);
  // Sample finer than a pixel at the nearest point of the surface (eye to axis, minus r).
  const e = sub(eye, c.c);
  const along = Math.max(-c.h / 2, Math.min(c.h / 2, dot3(e, a)));
  const nearest = Math.max(0.3, Math.hypot(...sub(e, a.map((x) => along * x))) - c.r);
  const step = Math.max(0.004, nearest / f / 1.5);
  for (let hh = -c.h / 2; hh <= c.h / 2; hh += step)
    for (let ang = 0; ang < 2 * Math.PI; ang += step / c.r) {
      const n = [0, 1, 2].map((j) => Math.cos(ang) * u[j] + Math.sin(ang) * v[j]);
      const p = [0, 1, 2].map((j) => c.c[j] + hh * a[j] + c.r * n[j]);
      const q = project(p);
      if (!q || dot3(n, sub(eye, p)) < 0) continue;
      const shade = 0.35 + 0.65 * Math.max(0, dot3(n, light));
      dot(q[0], q[1], [150 * shade, 105 * shade, 60 * shade], q[2], 1);
    }
}
// The frame at T: its obstacle points by distance, its edge points; drawn just in front of
// the surfaces they lie on.
const frame = at(frames, T);
const viridisish = (s) => [68 + 185 * s, 1 + 230 * s, 84 + (37 - 84) * s].map((x) => Math.max(0, Math.min(255, x)));
if (frame) {
  for (let i = 0; i < frame.obstacles.length; i += 3) {
    const q = project([frame.obstacles[i], frame.obstacles[i + 1], frame.obstacles[i + 2]]);
    if (q) dot(q[0], q[1], viridisish(1 - Math.min(1, q[2] / 20)), q[2] - 0.15, 3);
  }
  for (let i = 0; i < frame.edges.length; i += 3) {
    const q = project([frame.edges[i], frame.edges[i + 1], frame.edges[i + 2]]);
    if (q) dot(q[0], q[1], [245, 120, 10], q[2] - 0.15, 2);
  }
}
const polyline = (pts, c, r) => {
  for (let i = 1; i < pts.length; ++i) {
    const a = project(pts[i - 1]), b = project(pts[i]);
    if (a && b) line(a, b, c, r, (x, y, cc, z, rr) => dot(x, y, cc, z - 0.05, rr));
  }
};
polyline(track.slice(0, k + 1).map((s) => s.p), [30, 90, 220], 2);
const plan = at(horizons, T);
if (plan) polyline(plan.points, [20, 170, 60], 2);
{
  const q = project(vehicle);
  if (q) dot(q[0], q[1], [220, 20, 20], q[2] - 0.1, Math.max(3, Math.round((f * 0.1) / q[2])));
}

// ---- PNG --------------------------------------------------------------------------------
const crcTable = new Uint32Array(256).map((_, n) => {
  let c = n;
  for (let j = 0; j < 8; ++j) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});
const crc = (buf) => {
  let c = 0xffffffff;
  for (const b of buf) c = crcTable[(c ^ b) & 255] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
};
const chunk = (type, data) => {
  const head = Buffer.alloc(8);
  head.writeUInt32BE(data.length, 0);
  head.write(type, 4, "latin1");
  const tail = Buffer.alloc(4);
  tail.writeUInt32BE(crc(Buffer.concat([head.subarray(4), data])), 0);
  return Buffer.concat([head, data, tail]);
};
const ihdr = Buffer.alloc(13);
ihdr.writeUInt32BE(W, 0);
ihdr.writeUInt32BE(H, 4);
ihdr.set([8, 2, 0, 0, 0], 8); // 8-bit RGB
const raw = Buffer.alloc(H * (1 + 3 * W));
for (let y = 0; y < H; ++y) {
  raw[y * (1 + 3 * W)] = 0;
  Buffer.from(rgb.buffer, y * 3 * W, 3 * W).copy(raw, y * (1 + 3 * W) + 1);
}
writeFileSync(out, Buffer.concat([
  Buffer.from([137, 80, 78, 71, 13, 10, 26, 10]),
  chunk("IHDR", ihdr),
  chunk("IDAT", deflateSync(raw)),
  chunk("IEND", Buffer.alloc(0)),
]));
console.log(
  `${out}: ${W}x${H}; ${cylinders.length} cylinders, ${track.length} poses, ${frames.length} point frames ` +
    `(at t = ${T.toFixed(3)} s: ${frame ? frame.obstacles.length / 3 : 0} obstacle and ` +
    `${frame ? frame.edges.length / 3 : 0} edge points), plan at ${plan ? plan.t.toFixed(3) : "-"} s`,
);
