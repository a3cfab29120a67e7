// What the readers of tests/tools/mcap share: how a check fails, an MCAP file's bytes opened
// through its summary and indexes (@mcap/core's McapIndexedReader), as a viewer seeks, and
// read through as a stream; compressed chunks (zstd, lz4) by @mcap/support's decompressors,
// what Foxglove and Lichtblick load.
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { loadDecompressHandlers } = require("@mcap/support");

function fail(msg) {
  console.error("FAIL: " + msg);
  process.exit(1);
}

const decompressors = loadDecompressHandlers();

async function openIndexed(bytes) {
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, size) => new Uint8Array(bytes.buffer, bytes.byteOffset + Number(offset), Number(size)),
  };
  return McapIndexedReader.Initialize({ readable, decompressHandlers: await decompressors });
}

async function openStream() {
  return new McapStreamReader({ validateCrcs: true, decompressHandlers: await decompressors });
}

module.exports = { fail, openIndexed, openStream };
