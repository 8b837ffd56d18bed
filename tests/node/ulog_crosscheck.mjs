// Cross-check of our ULog reader against an independent one, @foxglove/ulog (npm, pinned in
// package-lock.json): every sample of the given topics/fields must carry the same values.
//
//   node ulog_crosscheck.mjs KESTREL FILE.ulg TOPIC:field,field,... [TOPIC:...]
//
// Ours: `KESTREL ulog dump FILE --topic TOPIC --fields ...` (floats printed with 17 digits, so
// they parse back to the very double; 64-bit integers in decimal). Theirs: readMessages().
// Both lists are put in timestamp order (foxglove yields DATA in timestamp order, we in file
// order) and compared exactly. Exit 0 when all match, 1 with the first differences.
import { execFileSync } from "node:child_process";
import { createRequire } from "node:module";
import { existsSync } from "node:fs";

const require = createRequire(import.meta.url);
let ULog, MessageType, FileReader;
try {
  ({ ULog, MessageType } = require("@foxglove/ulog"));
  ({ FileReader } = require("@foxglove/ulog/node"));
} catch (e) {
  console.error(`@foxglove/ulog is not installed (run \`make node-deps\`): ${e.message}`);
  process.exit(77); // ctest: skipped
}

const [kestrel, file, ...specs] = process.argv.slice(2);
if (!kestrel || !file || specs.length === 0) {
  console.error("usage: node ulog_crosscheck.mjs KESTREL FILE.ulg TOPIC:f1,f2 ...");
  process.exit(2);
}
if (!existsSync(file)) {
  console.error(`${file} not found: skipped`);
  process.exit(77);
}

// "q[2]" -> value.q[2]; "x" -> value.x; "a.b" -> value.a.b
function fieldOf(value, path) {
  let v = value;
  for (const part of path.split(".")) {
    const m = /^([^[]+)(?:\[(\d+)\])?$/.exec(part);
    v = v[m[1]];
    if (m[2] !== undefined) v = v[Number(m[2])];
  }
  return v;
}

function sameValue(ours, theirs) {
  if (typeof theirs === "bigint") return BigInt(ours) === theirs;
  if (typeof theirs === "boolean") return Number(ours) === (theirs ? 1 : 0);
  if (typeof theirs === "number") {
    if (Number.isNaN(theirs)) return ours.toLowerCase().includes("nan");
    return Number(ours) === theirs || (ours === "-0" && Object.is(theirs, -0));
  }
  return String(ours) === String(theirs);
}

const ulog = new ULog(new FileReader(file));
await ulog.open();
const theirs = new Map(); // topic -> [values]
const wanted = new Map(specs.map((s) => [s.split(":")[0], s.split(":")[1].split(",")]));
const ids = new Map(); // msgId -> topic (instance 0 only)
for (const [id, sub] of ulog.subscriptions)
  if (wanted.has(sub.name) && sub.multiId === 0) ids.set(id, sub.name);
for await (const msg of ulog.readMessages({ includeLogs: false, msgIds: new Set(ids.keys()) })) {
  if (msg.type !== MessageType.Data) continue;
  const topic = ids.get(msg.msgId);
  if (!theirs.has(topic)) theirs.set(topic, []);
  theirs.get(topic).push(msg.value);
}

let failures = 0;
let compared = 0;
for (const [topic, fields] of wanted) {
  const csv = execFileSync(kestrel, ["ulog", "dump", file, "--topic", topic, "--fields",
    ["timestamp", ...fields].join(",")], { encoding: "utf8", maxBuffer: 1 << 30 });
  const rows = csv.trim().split("\n").slice(1).map((line) => line.split(","));
  const stable = (list, t) => list.map((v, i) => [v, i]).sort((a, b) => {
    const ta = t(a[0]), tb = t(b[0]);
    return ta < tb ? -1 : ta > tb ? 1 : a[1] - b[1];
  }).map((p) => p[0]);
  const ourRows = stable(rows, (r) => BigInt(r[0]));
  const theirRows = stable(theirs.get(topic) ?? [], (v) => BigInt(v.timestamp));
  if (ourRows.length !== theirRows.length) {
    console.error(`${topic}: ${ourRows.length} samples from kestrel, ${theirRows.length} from @foxglove/ulog`);
    failures++;
    continue;
  }
  if (ourRows.length === 0) {
    console.error(`${topic}: no samples in ${file}`);
    failures++;
    continue;
  }
  for (let i = 0; i < ourRows.length; i++) {
    ["timestamp", ...fields].forEach((f, k) => {
      const v = fieldOf(theirRows[i], f);
      compared++;
      if (!sameValue(ourRows[i][k], v)) {
        if (failures < 10)
          console.error(`${topic}[${i}].${f}: kestrel ${ourRows[i][k]}, @foxglove/ulog ${v}`);
        failures++;
      }
    });
  }
  console.log(`${topic}: ${ourRows.length} samples x ${fields.length + 1} fields identical`);
}
console.log(`${file}: ${compared} values compared, ${failures} differences`);
process.exit(failures === 0 ? 0 : 1);
