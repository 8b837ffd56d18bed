// node-mavlink (an independent MAVLink implementation, pinned in tests/node) against our
// codec, both ways:
//   1. every frame mavlink_codec_tool encodes is split and parsed by node-mavlink: a valid
//      CRC (no CRC error, the splitter counts it valid) and the same field values;
//   2. node-mavlink encodes random messages of every type we know (v2, and v1 for ids
//      < 256), mixed with junk bytes and truncated frames; mavlink_codec_tool decodes the
//      stream fed in random splits and must return every frame with the same values.
// Usage: node crosscheck.mjs TOOL NODE_DIR TMPDIR
import { createRequire } from 'node:module';
import { execFileSync } from 'node:child_process';
import { writeFileSync, mkdirSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { Readable } from 'node:stream';
import { existsSync } from 'node:fs';

const [tool, nodeDir, tmpDir] = process.argv.slice(2);
if (!existsSync(join(nodeDir, 'node_modules', 'node-mavlink'))) {
  console.log(`SKIP: node-mavlink is not installed in ${nodeDir} (run make node-deps)`);
  process.exit(77);
}
const require = createRequire(resolve(nodeDir, 'package.json'));
const mav = require('node-mavlink');
const { minimal, common, MavLinkProtocolV1, MavLinkProtocolV2, MavLinkPacketSplitter,
        MavLinkPacketParser } = mav;
const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
const IDS = [0, 31, 32, 76, 82, 84, 331];

let failures = 0;
function fail(msg) {
  failures++;
  if (failures < 30) console.error('FAIL: ' + msg);
}

// Field values compared exactly: floats as float32, 64-bit integers as decimal strings.
function same(type, a, b) {
  if (type.startsWith('float')) return Math.fround(Number(a)) === Math.fround(Number(b));
  if (type.startsWith('uint64') || type.startsWith('int64')) return BigInt(a) === BigInt(b);
  return Number(a) === Number(b);
}
function compareFields(clazz, expected, actual, where) {
  for (const field of clazz.FIELDS) {
    const want = expected[field.source];
    const got = actual[field.name];
    if (want === undefined) { fail(`${where}: ${field.source} missing on our side`); continue; }
    if (field.length > 0) {
      for (let i = 0; i < field.length; i++)
        if (!same(field.type, want[i], got[i]))
          fail(`${where}: ${field.source}[${i}] ours ${want[i]} theirs ${got[i]}`);
    } else if (!same(field.type, want, got)) {
      fail(`${where}: ${field.source} ours ${want} theirs ${got}`);
    }
  }
}

async function parseWithNode(buffers) {
  let crcErrors = 0;
  const splitter = new MavLinkPacketSplitter({}, { onCrcError: () => crcErrors++ });
  const parser = new MavLinkPacketParser();
  const packets = [];
  const done = new Promise((resolve) => parser.on('end', resolve));
  parser.on('data', (p) => packets.push(p));
  Readable.from(buffers).pipe(splitter).pipe(parser);
  await done;
  return { packets, crcErrors, valid: splitter.validPackages,
           invalid: splitter.invalidPackages };
}

// ---- 1. ours -> node-mavlink -----------------------------------------------------------
async function oursToNode() {
  const lines = execFileSync(tool, ['encode']).toString().trim().split('\n').map(JSON.parse);
  // Split every frame into two reads at a varying point.
  const chunks = [];
  lines.forEach((l, i) => {
    const b = Buffer.from(l.frame, 'hex');
    const cut = 1 + (i * 7) % (b.length - 1);
    chunks.push(b.subarray(0, cut), b.subarray(cut));
  });
  const { packets, crcErrors, valid, invalid } = await parseWithNode(chunks);
  if (crcErrors !== 0 || invalid !== 0) fail(`node-mavlink: ${crcErrors} CRC errors, ${invalid} invalid`);
  if (valid !== lines.length) fail(`node-mavlink counted ${valid} valid packets of ${lines.length}`);
  if (packets.length !== lines.length) fail(`node-mavlink parsed ${packets.length} of ${lines.length}`);
  const seen = new Set();
  packets.forEach((p, i) => {
    const l = lines[i];
    if (p.header.msgid !== l.msgid) { fail(`frame ${i}: msgid ${p.header.msgid} != ${l.msgid}`); return; }
    if (p.header.seq !== (i & 0xff)) fail(`frame ${i}: seq ${p.header.seq}`);
    const clazz = REGISTRY[l.msgid];
    compareFields(clazz, l.fields, p.protocol.data(p.payload, clazz), `ours->node ${clazz.MSG_NAME} #${i}`);
    seen.add(l.msgid);
  });
  for (const id of IDS) if (!seen.has(id)) fail(`ours->node: message ${id} never checked`);
  console.log(`ours -> node-mavlink: ${packets.length} frames, ${seen.size} message types, CRC valid`);
}

// ---- 2. node-mavlink -> ours -----------------------------------------------------------
let seed = 12345;
function rand() {  // xorshift32: deterministic
  seed ^= seed << 13; seed >>>= 0;
  seed ^= seed >>> 17;
  seed ^= seed << 5; seed >>>= 0;
  return seed / 4294967296;
}
function randomValue(type, size) {
  const t = type.replace('[]', '');
  if (t === 'float') return Math.fround((rand() - 0.5) * 2000);
  if (t === 'double') return (rand() - 0.5) * 2000;
  if (t === 'uint64_t') return BigInt(Math.floor(rand() * 2 ** 32)) * 2n ** 32n + BigInt(Math.floor(rand() * 2 ** 32));
  if (t === 'int64_t') return BigInt(Math.floor(rand() * 2 ** 31));
  if (t.startsWith('uint8_t')) return Math.floor(rand() * 256);
  if (t === 'int8_t') return Math.floor(rand() * 256) - 128;
  if (t === 'uint16_t') return Math.floor(rand() * 65536);
  if (t === 'int16_t') return Math.floor(rand() * 65536) - 32768;
  if (t === 'uint32_t') return Math.floor(rand() * 2 ** 32);
  if (t === 'int32_t') return Math.floor(rand() * 2 ** 32) - 2 ** 31;
  throw new Error('no random value for ' + type + ' ' + size);
}
function randomMessage(clazz, sparse) {
  const m = new clazz();
  for (const f of clazz.FIELDS) {
    // sparse: extensions zero, so node-mavlink trims them and we must zero-extend
    const zero = sparse && f.extension;
    if (f.length > 0) m[f.name] = Array.from({ length: f.length }, () => zero ? 0 : randomValue(f.type, f.size));
    else m[f.name] = zero ? (f.type.startsWith('uint64') ? 0n : 0) : randomValue(f.type, f.size);
  }
  return m;
}
function fieldsOf(clazz, m) {
  const out = {};
  for (const f of clazz.FIELDS) out[f.source] = f.length > 0 ? m[f.name].map(String) : String(m[f.name]);
  return out;
}

function nodeToOurs() {
  const v2 = new MavLinkProtocolV2(1, 1);
  const v1 = new MavLinkProtocolV1(1, 1);
  const parts = [];
  const expected = [];
  let seq = 0;
  const junk = () => {
    const n = Math.floor(rand() * 12);
    const b = Buffer.alloc(n);
    for (let i = 0; i < n; i++) b[i] = rand() < 0.2 ? (rand() < 0.5 ? 0xfd : 0xfe) : Math.floor(rand() * 256);
    return b;
  };
  for (let i = 0; i < 300; i++) {
    const id = IDS[i % IDS.length];
    const clazz = REGISTRY[id];
    const msg = randomMessage(clazz, i % 3 === 0);
    const useV1 = id < 256 && i % 5 === 0;
    const frame = (useV1 ? v1 : v2).serialize(msg, seq & 0xff);
    parts.push(junk());
    if (i % 17 === 3) {
      // a truncated frame before the good one (a sender cut off mid-frame)
      parts.push(frame.subarray(0, Math.max(2, Math.floor(frame.length / 2))));
    }
    if (i % 23 === 7) {
      // a well-formed frame of a message we do not know (SYS_STATUS)
      const sys = randomMessage(REGISTRY[1], false);
      parts.push(v2.serialize(sys, 0));
    }
    parts.push(frame);
    expected.push({ msgid: id, version: useV1 ? 1 : 2, seq: seq & 0xff, fields: fieldsOf(clazz, msg) });
    seq++;
  }
  mkdirSync(tmpDir, { recursive: true });
  const file = join(tmpDir, 'node_frames.bin');
  writeFileSync(file, Buffer.concat(parts));
  for (const splitSeed of [1, 2, 3]) {
    const out = execFileSync(tool, ['decode', file, String(splitSeed)]).toString().trim().split('\n').map(JSON.parse);
    const counters = out.pop().counters;
    const frames = out;
    if (frames.length !== expected.length) fail(`node->ours (split ${splitSeed}): ${frames.length} frames decoded of ${expected.length}`);
    const n = Math.min(frames.length, expected.length);
    for (let i = 0; i < n; i++) {
      const e = expected[i], g = frames[i];
      if (g.msgid !== e.msgid || g.version !== e.version || g.seq !== e.seq) {
        fail(`node->ours #${i}: got msgid ${g.msgid} v${g.version} seq ${g.seq}, sent ${e.msgid} v${e.version} seq ${e.seq}`);
        continue;
      }
      const clazz = REGISTRY[e.msgid];
      // our side printed numbers; compare as the other side's field types
      const actual = {};
      for (const f of clazz.FIELDS) actual[f.name] = g.fields[f.source];
      compareFields(clazz, e.fields, actual, `node->ours ${clazz.MSG_NAME} #${i}`);
    }
    if (counters.unknown < 1) fail('node->ours: the unknown message was not counted');
    if (counters.bad_crc < 1) fail('node->ours: the truncated frames were not counted as bad');
    if (counters.junk_bytes < 1) fail('node->ours: junk bytes not counted');
    console.log(`node-mavlink -> ours (split seed ${splitSeed}): ${frames.length} frames, counters ${JSON.stringify(counters)}`);
  }
}

await oursToNode();
nodeToOurs();
if (failures > 0) {
  console.error(`${failures} mismatches`);
  process.exit(1);
}
console.log('crosscheck: node-mavlink and our codec agree both ways');
