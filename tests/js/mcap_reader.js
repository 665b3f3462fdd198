// Read an MCAP file with @mcap/core's McapIndexedReader, the reader Foxglove opens indexed files
// with (it finds each message through its chunk's message index), and print as JSON what came
// out: messages per topic, whether log times came in order, the JSON's own timestamps against
// the log times, for the whole file and for a time window.
// Usage: node tests/js/mcap_reader.js FILE START_NS END_NS
import { open } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";
import zstd from "@foxglove/wasm-zstd";

const [path, start, end] = process.argv.slice(2);
await zstd.isLoaded;
const file = await open(path, "r");
const readable = {
  size: async () => BigInt((await file.stat()).size),
  read: async (offset, length) => {
    const buffer = new Uint8Array(Number(length));
    await file.read(buffer, 0, Number(length), Number(offset));
    return buffer;
  },
};
const reader = await McapIndexedReader.Initialize({
  readable,
  decompressHandlers: { zstd: (data, size) => zstd.decompress(data, Number(size)) },
});
const text = new TextDecoder();

async function scan(args) {
  const counts = {};
  let last = -1n;
  let ordered = true;
  let stamped = 0;
  let mismatched = 0;
  for await (const m of reader.readMessages({ ...args, validateCrcs: true })) {
    const topic = reader.channelsById.get(m.channelId).topic;
    counts[topic] = (counts[topic] ?? 0) + 1;
    if (m.logTime < last) ordered = false;
    last = m.logTime;
    const msg = JSON.parse(text.decode(m.data));
    const stamp = msg.timestamp ?? msg.transforms?.[0]?.timestamp;
    if (stamp !== undefined) {
      stamped += 1;
      if (BigInt(stamp.sec) * 1000000000n + BigInt(stamp.nsec) !== m.logTime) mismatched += 1;
    }
  }
  return { counts, ordered, stamped, mismatched };
}

const out = {
  chunks: reader.chunkIndexes.length,
  all: await scan({}),
  window: await scan({ startTime: BigInt(start), endTime: BigInt(end) }),
};
await file.close();
process.stdout.write(JSON.stringify(out));
