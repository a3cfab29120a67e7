// A flight's flight.mcap read by independent readers, and held to its timeseries.csv.
//   node flight.cjs RUN_DIR IDL_FILE SCENARIO_FILE [LAYOUT]
// @mcap/core reads the file through its summary and indexes (as a viewer seeks) and as a
// stream with every CRC checked; @foxglove/omgidl-parser parses the schema each CDR channel
// embeds, and @foxglove/omgidl-serialization decodes every CDR payload against it.
// Checked:
//  - the omgidl schemas are the project's IDL verbatim; chunk indexes, statistics present;
//  - every message decodes (CDR against the IDL, the scene as JSON);
//  - each state equals timeseries.csv's cells of its vehicle and step, cell by cell (the
//    CSV prints 10 significant digits), for every cell the monitor took from a sample of
//    that step (link.csv, when there is one, says which step a row used); no such cell
//    lacks its message, and in lockstep no state lacks its cell;
//  - each reference or trajectory is for its channel's vehicle, with a finite horizon;
//  - each scene's vehicles stand where the CSV puts them (to the scene's millimetre);
//  - the metadata: the scenario's file, and the summary equal to summary.json but for its
//    provenance;
//  - a seek to mid-flight reads only what lies after it;
//  - with LAYOUT (docs/lichtblick-layout.json): every topic it shows is in the file, and
//    every message path it plots resolves to a number in that topic's decoded messages.
const fs = require("fs");
const path = require("path");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");

const { fail, openIndexed, openStream } = require("./lib.cjs");

function readCsv(file) {
  const lines = fs.readFileSync(file, "utf8").trimEnd().split("\n");
  const header = lines[0].split(",");
  const col = new Map(header.map((h, i) => [h, i]));
  return { col, rows: lines.slice(1).map((l) => l.split(",")) };
}

const norm = (v) => Math.hypot(v.x, v.y, v.z);
// What each CSV cell of a vehicle holds, from the decoded state (monitor/src/timeseries.cpp).
const CELLS = {
  x_m: (s) => s.truth_p_W_m.x, y_m: (s) => s.truth_p_W_m.y, z_m: (s) => s.truth_p_W_m.z,
  vx_mps: (s) => s.truth_v_W_mps.x, vy_mps: (s) => s.truth_v_W_mps.y, vz_mps: (s) => s.truth_v_W_mps.z,
  roll_rad: (s) => s.euler_rad.x, pitch_rad: (s) => s.euler_rad.y, yaw_rad: (s) => s.euler_rad.z,
  thrust_N: (s) => s.thrust_N,
  roll_cmd_rad: (s) => s.attitude_cmd_rad.x, pitch_cmd_rad: (s) => s.attitude_cmd_rad.y,
  az_cmd_mps2: (s) => s.accel_z_cmd_mps2,
  mode: (s) => ["tracking", "extrapolating", "hover"][s.mode],
  reported_err_m: (s) => norm(s.formation_error_m),
  avoiding_id: (s) => s.avoiding_id,
  avoid_ax_mps2: (s) => s.avoid_accel_W_mps2.x, avoid_ay_mps2: (s) => s.avoid_accel_W_mps2.y,
  est_err_m: (s) => Math.hypot(s.p_W_m.x - s.truth_p_W_m.x, s.p_W_m.y - s.truth_p_W_m.y, s.p_W_m.z - s.truth_p_W_m.z),
  role: (s) => ["leader", "follower"][s.role],
  term: (s) => s.term,
  consensus_x_m: (s) => s.consensus_W_m.x, consensus_y_m: (s) => s.consensus_W_m.y,
  link_latency_s: (s) => s.link_latency_s,
  safety: (s) => ["off", "idle", "active", "fallback"][s.safety],
  safety_change_mps2: (s) => norm(s.safety_accel_W_mps2),
  safety_stalest_s: (s) => s.safety_stalest_s,
  safety_beyond: (s) => (s.safety_beyond ? 1 : 0),
  plan_tube_m: (s) => s.plan_tube_m,
};

function same(cell, want) {
  if (typeof want === "string") return cell === want;
  const got = Number(cell);
  if (!Number.isFinite(want)) return cell === String(want) || (Number.isNaN(want) && cell.toLowerCase() === "nan");
  // %.10g: a relative rounding of at most 5e-10, and derived cells (norms) a little more.
  return Math.abs(got - want) <= 2e-9 * Math.max(Math.abs(want), 1e-300) + 1e-12;
}

async function main() {
  const [dir, idlFile, scenarioFile, layoutFile] = process.argv.slice(2);
  if (!scenarioFile) fail("usage: node flight.cjs RUN_DIR IDL_FILE SCENARIO_FILE");
  const bytes = fs.readFileSync(path.join(dir, "flight.mcap"));
  const idl = fs.readFileSync(idlFile, "utf8");
  const summaryJson = JSON.parse(fs.readFileSync(path.join(dir, "summary.json"), "utf8"));
  const csv = readCsv(path.join(dir, "timeseries.csv"));
  const linkFile = path.join(dir, "link.csv");
  const link = fs.existsSync(linkFile) ? readCsv(linkFile) : null;
  const lockstep = !summaryJson.link || summaryJson.link.mode === "lockstep";

  // Every CRC, streamed.
  const stream = await openStream();
  stream.append(bytes);
  let records = 0;
  for (let r; (r = stream.nextRecord()); ) records++;
  if (!stream.done()) fail("the stream reader did not reach the end magic");

  const reader = await openIndexed(bytes);
  if (!reader.statistics) fail("no statistics");
  if (reader.chunkIndexes.length < 1) fail("no chunk index");
  const decoders = new Map();
  for (const [id, ch] of reader.channelsById) {
    const schema = reader.schemasById.get(ch.schemaId);
    if (!schema) fail(`channel ${ch.topic} has no schema`);
    if (schema.encoding === "omgidl") {
      if (Buffer.from(schema.data).toString("utf8") !== idl) fail(`schema ${schema.name} is not the IDL verbatim`);
      if (ch.messageEncoding !== "cdr") fail(`${ch.topic}: encoding ${ch.messageEncoding}`);
      decoders.set(id, { kind: "cdr", reader: new MessageReader(schema.name, parseIDL(idl)), topic: ch.topic });
    } else if (schema.encoding === "jsonschema") {
      JSON.parse(Buffer.from(schema.data).toString("utf8"));
      if (schema.name !== "foxglove.SceneUpdate" || ch.messageEncoding !== "json") fail(`${ch.topic}: ${schema.name}`);
      decoders.set(id, { kind: "json", topic: ch.topic });
    } else fail(`schema encoding ${schema.encoding}`);
  }

  const states = new Map();  // "id/step" -> decoded state
  const lastOf = new Map();  // topic -> its last decoded message
  const scenes = [];
  let decoded = 0, references = 0;
  for await (const m of reader.readMessages()) {
    const d = decoders.get(m.channelId);
    if (d.kind === "json") {
      scenes.push({ t: m.logTime, msg: JSON.parse(Buffer.from(m.data).toString("utf8")) });
      decoded++;
      continue;
    }
    const msg = d.reader.readMessage(m.data);
    decoded++;
    lastOf.set(d.topic, msg);
    const who = Number(/\/(?:vehicle|leader)_(\d+)\//.exec(d.topic)[1]);
    if (d.topic.endsWith("/state")) {
      if (msg.vehicle_id !== who) fail(`${d.topic}: a state of vehicle ${msg.vehicle_id}`);
      states.set(`${who}/${msg.step}`, msg);
    } else {
      const id = d.topic.endsWith("/reference") ? msg.follower_id : msg.leader_id;
      if (id !== who) fail(`${d.topic}: for vehicle ${id}`);
      if (msg.p_W_m.length === 0 || !msg.p_W_m.every((p) => Number.isFinite(p.x + p.y + p.z))) fail(`${d.topic}: horizon`);
      references++;
    }
  }
  if (decoded !== Number(reader.statistics.messageCount)) fail(`decoded ${decoded} of ${reader.statistics.messageCount}`);

  // States against the CSV.
  const ids = [...csv.col.keys()].filter((h) => /^v\d+_x_m$/.test(h)).map((h) => Number(h.slice(1, -4)));
  const stepCol = csv.col.get("step");
  let cells = 0, compared = 0, skipped = 0;
  const used = new Set();
  const linkRow = new Map(link ? link.rows.map((row) => [Number(row[link.col.get("step")]), row]) : []);
  csv.rows.forEach((row) => {
    const k = Number(row[stepCol]);
    for (const id of ids) {
      if (row[csv.col.get(`v${id}_x_m`)] === "") continue;
      if (link && Number(linkRow.get(k)?.[link.col.get(`v${id}_step`)]) !== k) {
        skipped++;  // placed by dead reckoning from an older sample
        continue;
      }
      const s = states.get(`${id}/${k}`);
      if (!s) fail(`no state of vehicle ${id} at step ${k} in flight.mcap, though timeseries.csv has it`);
      used.add(`${id}/${k}`);
      for (const [name, f] of Object.entries(CELLS)) {
        const cell = row[csv.col.get(`v${id}_${name}`)];
        if (!same(cell, f(s))) fail(`vehicle ${id} step ${k} ${name}: csv ${cell}, mcap ${f(s)}`);
        cells++;
      }
      compared++;
    }
  });
  if (compared === 0) fail("no state compared");
  if (lockstep) for (const key of states.keys()) if (!used.has(key)) fail(`state ${key} has no row in timeseries.csv`);

  // The scene's vehicles where the CSV puts them.
  const rowOfStep = new Map(csv.rows.map((row) => [Number(row[stepCol]), row]));
  const dt = Number(csv.rows[1][csv.col.get("t_s")]) - Number(csv.rows[0][csv.col.get("t_s")]);
  const t0 = scenes.length ? scenes[0].t : 0n;
  let placed = 0;
  for (const sc of scenes) {
    const k = Math.round(Number(sc.t - t0) / 1e9 / dt) + Number(csv.rows[0][stepCol]);
    const row = rowOfStep.get(k);
    for (const e of sc.msg.entities) {
      const m = /^vehicle_(\d+)$/.exec(e.id);
      if (!m || !row || row[csv.col.get(`v${m[1]}_x_m`)] === "") continue;
      const p = e.spheres[0].pose.position;
      for (const [axis, c] of [["x", "x_m"], ["y", "y_m"], ["z", "z_m"]])
        if (Math.abs(p[axis] - Number(row[csv.col.get(`v${m[1]}_${c}`)])) > 6e-4) fail(`scene at step ${k}: vehicle ${m[1]} ${axis}`);
      placed++;
    }
  }
  if (scenes.length === 0 || placed === 0) fail("no scene placed a vehicle");

  // Metadata.
  const meta = new Map();
  for await (const m of reader.readMetadata()) meta.set(m.name, m.metadata);
  if (!meta.has("scenario") || meta.get("scenario").get("file") !== fs.readFileSync(scenarioFile, "utf8"))
    fail("metadata 'scenario' does not hold the scenario's file");
  // The summary as the recording process wrote it: skein run then names itself in the
  // file's "run" block (provenance), so that block may differ.
  const s = JSON.parse(meta.get("summary")?.get("json") ?? "null");
  // What skein run adds to summary.json once the recording is finished: its own provenance
  // and the vehicles' traffic files summed.
  const judged = (j) => JSON.stringify({ ...j, run: undefined, traffic: undefined });
  if (!s || judged(s) !== judged(summaryJson)) fail("metadata 'summary' differs from summary.json");

  // A seek to mid-flight.
  const start = reader.statistics.messageStartTime, end = reader.statistics.messageEndTime;
  const mid = start + (end - start) / 2n;
  let after = 0;
  for await (const m of reader.readMessages({ startTime: mid })) {
    if (m.logTime < mid) fail("a seek returned a message before its start");
    after++;
  }
  if (after === 0 || after >= decoded) fail(`a seek to mid-flight read ${after} of ${decoded}`);

  let layoutPaths = 0;
  if (layoutFile) {
    const topics = new Set([...reader.channelsById.values()].map((c) => c.topic));
    const layout = JSON.parse(fs.readFileSync(layoutFile, "utf8"));
    for (const [id, cfg] of Object.entries(layout.configById)) {
      for (const t of Object.keys(cfg.topics || {})) if (!topics.has(t)) fail(`layout ${id}: no topic ${t} in the file`);
      if (cfg.topicPath && !topics.has(cfg.topicPath)) fail(`layout ${id}: no topic ${cfg.topicPath}`);
      for (const p of cfg.paths || []) {
        const [topic, ...fields] = p.value.split(".");
        let v = lastOf.get(topic);
        if (v === undefined) fail(`layout ${id}: no message on ${topic}`);
        for (const f of fields) v = v?.[f];
        if (typeof v !== "number") fail(`layout ${id}: ${p.value} is not a number in the file`);
        layoutPaths++;
      }
    }
  }

  console.log(`ok: ${records} records streamed with CRCs, ${reader.chunkIndexes.length} chunks indexed; ` +
              `${decoded} messages decoded (${states.size} states, ${references} references or trajectories, ${scenes.length} scenes); ` +
              `${compared} states equal to timeseries.csv (${cells} cells), ${skipped} dead-reckoned cells skipped; ` +
              `${after} messages after a seek to mid-flight` + (layoutFile ? `; the layout's ${layoutPaths} plotted paths resolve` : ""));
}

main().catch((e) => fail(e.stack || String(e)));
