// Reads back a `kestrel export RUN_DIR --format mcap` file with @mcap/core (npm, pinned in
// package-lock.json), an independent MCAP reader, and checks it against the run folder:
//   - every record reads back (stream reader, chunk CRCs validated), the data section CRC
//     (computed here with @foxglove/crc) and the summary CRC (indexed reader) check;
//   - schema names and message counts per topic equal what the run folder holds, counted
//     here from its CSV files: /tf and /vehicle/pose one per trajectory.csv row, /commands
//     one per commands.csv row, /horizons one per distinct horizons.csv time, /scene one;
//   - log times never decrease, and each message's timestamp is its log time;
//   - the summary's chunk indexes seek: reading from the middle time gives exactly the
//     messages at or after it; the first /tf translation is trajectory.csv's first row;
//   - /scene holds one cylinder per cylinder in scene.yaml.
//
//   node mcap_readback.mjs FILE.mcap RUN_DIR
// Exit 0 when every check holds, 1 with the failures, 77 when @mcap/core is not installed.
import { createRequire } from "node:module";
import { readFileSync } from "node:fs";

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
  const lines = readFileSync(`${runDir}/${name}`, "utf8").split("\n").filter((l) => l.length);
  const header = lines[0].split(",");
  return lines.slice(1).map((l) => {
    const cells = l.split(",");
    return Object.fromEntries(header.map((h, i) => [h, cells[i]]));
  });
};
const trajectory = csvRows("trajectory.csv");
const expected = {
  "/scene": ["foxglove.SceneUpdate", 1],
  "/tf": ["foxglove.FrameTransform", trajectory.length],
  "/vehicle/pose": ["foxglove.PoseInFrame", trajectory.length],
  "/horizons": ["foxglove.SceneUpdate", new Set(csvRows("horizons.csv").map((r) => r.t_s)).size],
  "/commands": ["kestrel.Command", csvRows("commands.csv").length],
};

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
  if (topic === "/tf" && !firstTf) firstTf = value;
  if (topic === "/scene") sceneMessage = value;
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
const sceneText = readFileSync(`${runDir}/scene.yaml`, "utf8");
const cylinders = (sceneText.match(/type: cylinder/g) ?? []).length;
const obstacles = sceneMessage?.entities.find((e) => e.id === "obstacles");
check(obstacles && obstacles.cylinders.length === cylinders,
      `/scene: ${obstacles?.cylinders.length} cylinders, scene.yaml has ${cylinders}`);

if (failures.length) {
  console.log(`${file}: ${failures.length} check(s) failed:\n  ` + failures.slice(0, 20).join("\n  "));
  process.exit(1);
}
console.log(
  `${file}: OK: ${messages} messages (${Object.entries(perTopic).map(([t, n]) => `${t} ${n}`).join(", ")}), ` +
    `${recordCounts.Chunk} chunks, CRCs check, seek from the middle gives ${fromMiddle}`,
);
