// What the readers of tests/tools/mcap share: how a check fails, and an MCAP file's bytes
// opened through its summary and indexes (@mcap/core's McapIndexedReader), as a viewer seeks.
const { McapIndexedReader } = require("@mcap/core");

function fail(msg) {
  console.error("FAIL: " + msg);
  process.exit(1);
}

function openIndexed(bytes) {
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, size) => new Uint8Array(bytes.buffer, bytes.byteOffset + Number(offset), Number(size)),
  };
  return McapIndexedReader.Initialize({ readable });
}

module.exports = { fail, openIndexed };
