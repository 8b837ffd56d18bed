// Reads back a `kestrel export RUN_DIR --format mcap` file with @mcap/core (npm, pinned in
// package-lock.json), an independent MCAP reader, and checks it against the run folder:
//   - every record reads back (stream reader, chunk CRCs validated), the data section CRC
//     (computed here with @foxglove/crc) and the summary CRC (indexed reader) check;
//   - schema names and message counts per topic equal what the run folder holds, counted
//     here from its CSV files: /tf and /vehicle/pose one per trajectory.csv row, /commands
//     one per commands.csv row, /horizons one per distinct horizons.csv time, /scene one;
//   - log times never decrease, and each message's timestamp is its log time;
//   - rows before t = 0 (a replay's) are left out; without scene.yaml there is no /scene;
//   - the summary's chunk indexes seek: reading from the middle time gives exactly the
//     messages at or after it; the first /tf translation is trajectory.csv's first row;
//   - /scene holds one cylinder per cylinder in scene.yaml;
//   - /points/obstacles and /points/edges (foxglove.PointCloud): one message per points.bin
//     record (parsed here from the documented layout), each with exactly that record's
//     points, byte for byte (base64 decoded by Node's Buffer), at its capture time;
//   - with depth.bin and /depth in the file (foxglove.RawImage 16UC1): one image per record,
//     its size, step and pixels those of the record, and one world -> camera /tf each.
//
//   node mcap_readback.mjs FILE.mcap RUN_DIR
// Exit 0 when every check holds, 1 with the failures, 77 when @mcap/core is not installed.
import { createRequire } from "node:module";
import { existsSync, readFileSync } from "node:fs";

const require = createRequire(import.meta.url);
let McapStreamReader, McapIndexedReader, crc32;
try {
  ({ McapStreamReader, McapIndexedReader } = require("@mcap/core"));
  ({ crc32 } = require("@foxglove/crc"));
} catch (e) {
  console.error(`@mcap/core is not installed (run \`make node-deps\`): ${e.message}`);
  process.exit(77); // ctest: skipped
}

const [file, runDir] = process.argv.slice(2);
if (!file || !runDir) {
  console.error("usage: node mcap_readback.mjs FILE.mcap RUN_DIR");
  process.exit(2);
}
const bytes = new Uint8Array(readFileSync(file));
const failures = [];
const check = (ok, what) => {
  if (!ok) failures.push(what);
};

// What the run folder holds, from its CSV files.
const csvRows = (name) => {
  const text = readFileSync(`${runDir}/${name}`, "utf8");
  // A last line without its newline is cut (a killed run): the export skips it.
  const whole = text.endsWith("\n") ? text : text.slice(0, text.lastIndexOf("\n") + 1);
  const lines = whole.split("\n").filter((l) => l.length);
  const header = lines[0].split(",");
  return lines.slice(1).map((l) => {
    const cells = l.split(",");
    return Object.fromEntries(header.map((h, i) => [h, cells[i]]));
  });
};
// Rows before t = 0 (a replay's poses before its first depth frame) are not exported.
const trajectory = csvRows("trajectory.csv").filter((r) => Number(r.t_s) >= 0);

// points.bin and depth.bin (docs/file-formats.md, "Run folder"), read from their layout.
const binRecords = (name, headerBytes, magic, payload) => {
  let buf;
  try {
    buf = readFileSync(`${runDir}/${name}`);
  } catch {
    return null;
  }
  const v = new DataView(buf.buffer, buf.byteOffset, buf.byteLength);
  const out = [];
  for (let at = 0; at + headerBytes <= buf.length; ) {
    if (buf.subarray(at, at + 4).toString("latin1") !== magic) {
      failures.push(`${name}: no ${magic} magic at byte ${at}`);
      break;
    }
    const r = payload(v, at);
    if (at + headerBytes + r.bytes > buf.length) break; // a cut last record
    r.data = buf.subarray(at + headerBytes, at + headerBytes + r.bytes);
    out.push(r);
    at += headerBytes + r.bytes;
  }
  return out;
};
const pointFrames = binRecords("points.bin", 48, "KPT1", (v, at) => {
  const obstacles = v.getUint32(at + 4, true);
  const edges = v.getUint32(at + 8, true);
  return { obstacles, edges, t: v.getBigInt64(at + 16, true), bytes: 12 * (obstacles + edges) };
});
const depthFrames = binRecords("depth.bin", 112, "KDP1", (v, at) => {
  const width = v.getUint32(at + 4, true);
  const height = v.getUint32(at + 8, true);
  return { width, height, t: v.getBigInt64(at + 16, true), bytes: 2 * width * height };
});

const hasScene = existsSync(`${runDir}/scene.yaml`); // a replay of a dataset has none
const expected = {
  ...(hasScene ? { "/scene": ["foxglove.SceneUpdate", 1] } : {}),
  "/tf": ["foxglove.FrameTransform", trajectory.length],
  "/vehicle/pose": ["foxglove.PoseInFrame", trajectory.length],
  "/horizons": ["foxglove.SceneUpdate", new Set(csvRows("horizons.csv").map((r) => r.t_s)).size],
  "/commands": ["kestrel.Command", csvRows("commands.csv").length],
};
if (pointFrames) {
  expected["/points/obstacles"] = ["foxglove.PointCloud", pointFrames.length];
  expected["/points/edges"] = ["foxglove.PointCloud", pointFrames.length];
  check(pointFrames.length > 0, "points.bin holds no frame");
}
const pointMessages = { "/points/obstacles": [], "/points/edges": [] };
const depthMessages = [];
let cameraTransforms = 0;

// 1. Every record, in file order, through the stream reader (chunk CRCs validated).
const stream = new McapStreamReader({ validateCrcs: true, includeChunks: true });
stream.append(bytes);
const recordCounts = {};
const channels = new Map();
const schemas = new Map();
const perTopic = {};
let lastLogTime = -1n;
let messages = 0;
let firstTf;
let sceneMessage;
for (let r; (r = stream.nextRecord()); ) {
  recordCounts[r.type] = (recordCounts[r.type] ?? 0) + 1;
  if (r.type === "Schema") schemas.set(r.id, r);
  if (r.type === "Channel" && !channels.has(r.id)) channels.set(r.id, r);
  if (r.type !== "Message") continue;
  ++messages;
  const channel = channels.get(r.channelId);
  const topic = channel.topic;
  perTopic[topic] = (perTopic[topic] ?? 0) + 1;
  check(r.logTime >= lastLogTime, `${topic}: log time ${r.logTime} before ${lastLogTime}`);
  lastLogTime = r.logTime;
  check(r.publishTime === r.logTime, `${topic}: publish time differs from log time`);
  const value = JSON.parse(new TextDecoder().decode(r.data));
  const stamp = value.timestamp ?? value.entities?.[0]?.timestamp;
  check(
    stamp && BigInt(stamp.sec) * 1000000000n + BigInt(stamp.nsec) === r.logTime,
    `${topic}: message timestamp ${JSON.stringify(stamp)} is not its log time ${r.logTime}`,
  );
  if (topic === "/tf" && !firstTf && value.child_frame_id === "body") firstTf = value;
  if (topic === "/tf" && value.child_frame_id === "camera") ++cameraTransforms;
  if (topic === "/scene") sceneMessage = value;
  if (topic in pointMessages) pointMessages[topic].push({ logTime: r.logTime, value });
  if (topic === "/depth") depthMessages.push({ logTime: r.logTime, value });
}
const hasDepthTopic = [...channels.values()].some((c) => c.topic === "/depth");
if (hasDepthTopic) {
  check(depthFrames && depthFrames.length > 0, "/depth in the file, but no depth.bin records");
  expected["/depth"] = ["foxglove.RawImage", depthFrames?.length ?? 0];
  expected["/tf"][1] += depthFrames?.length ?? 0; // world -> camera per image
  check(cameraTransforms === (depthFrames?.length ?? 0),
        `${cameraTransforms} world -> camera transforms, ${depthFrames?.length} depth images`);
}
check(stream.done(), "the stream reader did not reach the end magic");
for (const type of ["Header", "DataEnd", "Footer", "Statistics", "ChunkIndex", "MessageIndex"])
  check((recordCounts[type] ?? 0) > 0, `no ${type} record`);

for (const [topic, [schema, count]] of Object.entries(expected)) {
  const channel = [...channels.values()].find((c) => c.topic === topic);
  check(channel, `no channel ${topic}`);
  if (!channel) continue;
  check(channel.messageEncoding === "json", `${topic}: encoding ${channel.messageEncoding}`);
  const s = schemas.get(channel.schemaId);
  check(s && s.name === schema && s.encoding === "jsonschema", `${topic}: schema ${s?.name}`);
  check(perTopic[topic] === count, `${topic}: ${perTopic[topic]} messages, the run holds ${count}`);
}
check(channels.size === Object.keys(expected).length, `${channels.size} channels`);

// 2. The data section CRC, computed independently of the writer.
const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
const footerAt = bytes.length - 8 - (1 + 8 + 20);
const summaryStart = Number(view.getBigUint64(footerAt + 9, true));
const dataEndAt = summaryStart - 13;
check(bytes[dataEndAt] === 0x0f, "no Data End record just before the summary");
const dataCrc = view.getUint32(dataEndAt + 9, true);
check(dataCrc === crc32(bytes.subarray(0, dataEndAt)), `data section CRC ${dataCrc} does not check`);

// 3. The summary through the indexed reader (it validates the summary CRC), and seeking.
const readable = {
  size: async () => BigInt(bytes.length),
  read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
};
const indexed = await McapIndexedReader.Initialize({ readable });
check(indexed.footer.summaryCrc !== 0, "summary CRC not written");
check(indexed.dataSectionCrc === dataCrc, "indexed reader sees another data CRC");
check(indexed.chunkIndexes.length === recordCounts.Chunk, "chunk index count");
const stats = indexed.statistics;
check(stats && stats.messageCount === BigInt(messages), `statistics: ${stats?.messageCount} messages`);
for (const [id, n] of stats.channelMessageCounts)
  check(Number(n) === perTopic[indexed.channelsById.get(id).topic], `statistics: channel ${id}`);
const all = [];
for await (const m of indexed.readMessages()) all.push(m.logTime);
check(all.length === messages, `indexed read: ${all.length} messages of ${messages}`);
const middle = all[Math.floor(all.length / 2)];
let fromMiddle = 0;
for await (const m of indexed.readMessages({ startTime: middle })) {
  check(m.logTime >= middle, "a seek returned an earlier message");
  ++fromMiddle;
}
check(fromMiddle === all.filter((t) => t >= middle).length, `seek to ${middle}: ${fromMiddle} messages`);

// 4. Content against the run folder.
const t0 = trajectory[0];
check(
  firstTf &&
    Math.abs(firstTf.translation.x - Number(t0.px)) < 1e-9 &&
    Math.abs(firstTf.translation.y - Number(t0.py)) < 1e-9 &&
    Math.abs(firstTf.translation.z - Number(t0.pz)) < 1e-9,
  `first /tf ${JSON.stringify(firstTf?.translation)} is not trajectory.csv's first row`,
);
if (hasScene) {
  const sceneText = readFileSync(`${runDir}/scene.yaml`, "utf8");
  const cylinders = (sceneText.match(/type: cylinder/g) ?? []).length;
  const obstacles = sceneMessage?.entities.find((e) => e.id === "obstacles");
  check(obstacles && obstacles.cylinders.length === cylinders,
        `/scene: ${obstacles?.cylinders.length} cylinders, scene.yaml has ${cylinders}`);
}

// 5. Points and depth images against points.bin and depth.bin, record by record.
let pointsChecked = 0;
for (const [topic, kind] of [["/points/obstacles", "obstacles"], ["/points/edges", "edges"]]) {
  if (!pointFrames) break;
  const got = pointMessages[topic];
  for (let i = 0; i < Math.min(got.length, pointFrames.length); ++i) {
    const f = pointFrames[i];
    const { value, logTime } = got[i];
    check(logTime === BigInt(f.t), `${topic} ${i}: log time ${logTime}, capture ${f.t}`);
    check(value.point_stride === 12 && value.frame_id === "world", `${topic} ${i}: stride / frame`);
    const fields = value.fields.map((x) => `${x.name}:${x.offset}:${x.type}`).join(",");
    check(fields === "x:0:7,y:4:7,z:8:7", `${topic} ${i}: fields ${fields}`);
    const data = Buffer.from(value.data, "base64");
    const n = kind === "obstacles" ? f.obstacles : f.edges;
    const from = kind === "obstacles" ? 0 : 12 * f.obstacles;
    check(data.length === 12 * n, `${topic} ${i}: ${data.length / 12} points, points.bin has ${n}`);
    check(Buffer.compare(data, f.data.subarray(from, from + 12 * n)) === 0,
          `${topic} ${i}: points differ from points.bin`);
    pointsChecked += n;
  }
}
let pixelsChecked = 0;
if (hasDepthTopic && depthFrames) {
  for (let i = 0; i < Math.min(depthMessages.length, depthFrames.length); ++i) {
    const f = depthFrames[i];
    const { value, logTime } = depthMessages[i];
    check(logTime === BigInt(f.t), `/depth ${i}: log time ${logTime}, capture ${f.t}`);
    check(value.encoding === "16UC1" && value.frame_id === "camera", `/depth ${i}: encoding`);
    check(value.width === f.width && value.height === f.height && value.step === 2 * f.width,
          `/depth ${i}: ${value.width}x${value.height} step ${value.step}`);
    const data = Buffer.from(value.data, "base64");
    check(Buffer.compare(data, f.data) === 0, `/depth ${i}: pixels differ from depth.bin`);
    pixelsChecked += data.length / 2;
  }
}

if (failures.length) {
  console.log(`${file}: ${failures.length} check(s) failed:\n  ` + failures.slice(0, 20).join("\n  "));
  process.exit(1);
}
console.log(
  `${file}: OK: ${messages} messages (${Object.entries(perTopic).map(([t, n]) => `${t} ${n}`).join(", ")}), ` +
    `${recordCounts.Chunk} chunks, CRCs check, seek from the middle gives ${fromMiddle}, ` +
    `${pointsChecked} points and ${pixelsChecked} depth pixels equal to the run folder's`,
);
