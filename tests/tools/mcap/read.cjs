// An independent reader for skein's MCAP files: @mcap/core (Foxglove's TypeScript library),
// once through the indexes (summary, chunk indexes, message indexes: how a viewer seeks)
// and once as a stream with every CRC checked. Checks the sample that tests/test_mcap.cpp
// writes (what it holds is in that test) and prints what it read.
//   node read.cjs FILE
const fs = require("fs");

const { fail, openIndexed, openStream } = require("./lib.cjs");

async function main() {
  const path = process.argv[2];
  const bytes = fs.readFileSync(path);
  const reader = await openIndexed(bytes);
  const stats = reader.statistics;
  if (!stats) fail("no statistics record in the summary");
  if (reader.chunkIndexes.length < 2) fail(`expected several chunks, the index has ${reader.chunkIndexes.length}`);
  if (reader.schemasById.size !== 2) fail(`schemas: ${reader.schemasById.size}`);
  if (reader.channelsById.size !== 3) fail(`channels: ${reader.channelsById.size}`);
  const topics = [...reader.channelsById.values()].map((c) => c.topic).sort();
  if (topics.join(",") !== "/skein/a,/skein/b,/skein/c") fail(`topics: ${topics}`);
  // Every message, in time order, with the payload the writer gave it.
  let n = 0;
  let last = -1n;
  const seq = new Map();
  for await (const m of reader.readMessages()) {
    if (m.logTime < last) fail("messages out of time order");
    last = m.logTime;
    const topic = reader.channelsById.get(m.channelId).topic;
    const text = Buffer.from(m.data).toString("utf8");
    const want = JSON.stringify({ topic, t_ns: Number(m.logTime) });
    if (text !== want) fail(`message ${n}: ${text}, expected ${want}`);
    if (m.sequence !== (seq.get(m.channelId) || 0) + 1) fail(`channel ${topic}: sequence ${m.sequence}`);
    seq.set(m.channelId, m.sequence);
    ++n;
  }
  if (BigInt(n) !== stats.messageCount) fail(`read ${n} messages, the statistics say ${stats.messageCount}`);
  // A seek: only the second half of the flight, through the chunk indexes.
  const mid = (stats.messageStartTime + stats.messageEndTime) / 2n;
  let later = 0;
  for await (const m of reader.readMessages({ startTime: mid })) {
    if (m.logTime < mid) fail("a seek returned an earlier message");
    ++later;
  }
  if (later === 0 || later >= n) fail(`a seek to the middle read ${later} of ${n}`);
  // Metadata, by name through its index.
  const meta = [];
  for await (const m of reader.readMetadata({ name: "scenario" })) meta.push(m);
  if (meta.length !== 1 || meta[0].metadata.get("name") !== "sample") fail("metadata 'scenario' not found whole");
  // The stream, every CRC validated (chunks, data section, summary).
  const stream = await openStream();
  stream.append(new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.length));
  let records = 0;
  let footer = false;
  for (let r; (r = stream.nextRecord()); ) {
    ++records;
    footer = footer || r.type === "Footer";
  }
  if (!stream.done()) fail("the stream reader did not reach the end");
  if (!footer) fail("no footer");
  console.log(`ok: ${n} messages in ${reader.chunkIndexes.length} chunks on ${reader.channelsById.size} channels, ` +
              `${later} after a seek to the middle, ${records} records with every CRC valid`);
}

main().catch((e) => fail(e.stack || String(e)));
