// skein's ROS 2 interface package held to the IDL and to what skein published:
//   node ros2.cjs RUN_DIR MSG_DIR IDL_FILE
// - every .msg of MSG_DIR parses (@foxglove/rosmsg, ROS 2 grammar), with its dependencies;
// - its fields are the IDL struct's, in order, names lower-cased;
// - every CDR payload of RUN_DIR/flight.mcap (states, references, trajectories) decodes
//   against its .msg (@foxglove/rosmsg2-serialization) to the same values, field for field,
//   as against the IDL (@foxglove/omgidl-serialization): the package is wire-identical.
const fs = require("fs");
const path = require("path");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader: IdlReader } = require("@foxglove/omgidl-serialization");
const { parse: parseMsg } = require("@foxglove/rosmsg");
const { MessageReader: RosReader } = require("@foxglove/rosmsg2-serialization");

const { fail, openIndexed } = require("./lib.cjs");

const [dir, msgDir, idlFile] = process.argv.slice(2);
if (!idlFile) fail("usage: node ros2.cjs RUN_DIR MSG_DIR IDL_FILE");
const idl = fs.readFileSync(idlFile, "utf8");
const idlDefs = parseIDL(idl);

// A .msg with the definitions it uses appended, as ROS 2 tools concatenate them.
function msgText(name, seen = new Set([name])) {
  const own = fs.readFileSync(path.join(msgDir, name + ".msg"), "utf8");
  let text = own;
  for (const line of own.split("\n")) {
    const t = line.replace(/#.*/, "").trim().split(/\s+/)[0];
    const base = t && t.replace(/\[.*\]$/, "");
    if (base && /^[A-Z]/.test(base) && !seen.has(base)) {
      seen.add(base);
      text += `\n${"=".repeat(80)}\nMSG: skein_msgs/${base}\n` + fs.readFileSync(path.join(msgDir, base + ".msg"), "utf8");
    }
  }
  return text;
}

const readers = new Map();
for (const file of fs.readdirSync(msgDir).filter((f) => f.endsWith(".msg"))) {
  const name = file.slice(0, -4);
  const defs = parseMsg(msgText(name), { ros2: true });
  const own = defs[0].definitions.filter((d) => !d.isConstant).map((d) => d.name);
  const struct = idlDefs.find((d) => d.name === `skein::msg::${name}`);
  if (!struct) fail(`${file}: no struct skein::msg::${name} in the IDL`);
  const want = struct.definitions.map((d) => d.name.toLowerCase());
  if (own.join(",") !== want.join(",")) fail(`${file}: fields ${own} differ from the IDL's ${want}`);
  readers.set(name, new RosReader(defs));
}

function same(a, b, where) {
  if (Array.isArray(a) || ArrayBuffer.isView(a)) {
    if (a.length !== b.length) fail(`${where}: length ${a.length} vs ${b.length}`);
    for (let i = 0; i < a.length; i++) same(a[i], b[i], `${where}[${i}]`);
  } else if (a !== null && typeof a === "object") {
    for (const k of Object.keys(a)) same(a[k], b[k.toLowerCase()], `${where}.${k}`);
  } else if (String(a) !== String(b)) {
    fail(`${where}: ${a} (IDL) vs ${b} (.msg)`);
  }
}

(async () => {
  const bytes = fs.readFileSync(path.join(dir, "flight.mcap"));
  const reader = await openIndexed(bytes);
  const idlReaders = new Map();
  const counts = {};
  for await (const m of reader.readMessages()) {
    const ch = reader.channelsById.get(m.channelId);
    if (ch.messageEncoding !== "cdr") continue;
    const schema = reader.schemasById.get(ch.schemaId);
    const type = schema.name.split("::").pop();
    if (!idlReaders.has(type)) idlReaders.set(type, new IdlReader(schema.name, parseIDL(Buffer.from(schema.data).toString("utf8"))));
    const ros = readers.get(type);
    if (!ros) fail(`no ${type}.msg`);
    same(idlReaders.get(type).readMessage(m.data), ros.readMessage(m.data), `${ch.topic}@${m.logTime}`);
    counts[type] = (counts[type] || 0) + 1;
  }
  if (!counts.VehicleState && !counts.CompactVehicleState) fail("no state decoded");
  console.log(`ok: ${readers.size} .msg files parse and match the IDL; payloads decoded alike: ` +
              Object.entries(counts).map(([t, n]) => `${n} ${t}`).join(", "));
})().catch((e) => fail(e.stack || String(e)));
