// Decode MCAP recordings with Foxglove's JavaScript libraries, as Foxglove's app does: the
// records with @mcap/core, each channel's ros2msg schema with @foxglove/rosmsg, its CDR messages
// with @foxglove/rosmsg2-serialization. Only the schema text in the file is used.
//
//     node tests/js/decode_recording.mjs FILE.mcap [FILE.mcap ...]
//
// Prints one JSON object: per topic its schema name, how many messages decoded and failed;
// the transforms of /tf_static (parent, child, translation, rotation); the frame pairs of /tf;
// the last /odom's frames and pose. Exit code 1 if a message does not decode.
import { readFileSync } from "node:fs";

import { McapStreamReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error("usage: node decode_recording.mjs FILE.mcap [FILE.mcap ...]");
  process.exit(2);
}

const topics = {};
const tfStatic = [];
const tfPairs = {};
let lastOdom = null;
let failed = 0;

for (const file of files) {
  const reader = new McapStreamReader({ validateCrcs: true });
  reader.append(new Uint8Array(readFileSync(file)));
  const schemas = new Map();
  const channels = new Map();
  for (let record; (record = reader.nextRecord()) !== undefined; ) {
    if (record.type === "Schema") {
      schemas.set(record.id, record);
    } else if (record.type === "Channel") {
      const schema = schemas.get(record.schemaId);
      if (!schema || schema.encoding !== "ros2msg" || record.messageEncoding !== "cdr") {
        throw new Error(`${file}: channel ${record.topic} is not cdr with a ros2msg schema`);
      }
      const text = new TextDecoder().decode(schema.data);
      const definitions = parse(text, { ros2: true });
      channels.set(record.id, { topic: record.topic, reader: new MessageReader(definitions) });
      topics[record.topic] ??= { schema: schema.name, decoded: 0, failed: 0 };
    } else if (record.type === "Message") {
      const channel = channels.get(record.channelId);
      let msg;
      try {
        msg = channel.reader.readMessage(record.data);
        topics[channel.topic].decoded += 1;
      } catch (error) {
        topics[channel.topic].failed += 1;
        failed += 1;
        continue;
      }
      if (channel.topic === "/tf_static") {
        for (const t of msg.transforms) {
          tfStatic.push({ parent: t.header.frame_id, child: t.child_frame_id,
                          translation: t.transform.translation, rotation: t.transform.rotation });
        }
      } else if (channel.topic === "/tf") {
        for (const t of msg.transforms) {
          const key = `${t.header.frame_id} -> ${t.child_frame_id}`;
          tfPairs[key] = (tfPairs[key] ?? 0) + 1;
        }
      } else if (channel.topic === "/odom") {
        lastOdom = { frame: msg.header.frame_id, child: msg.child_frame_id,
                     position: msg.pose.pose.position, covariance: Array.from(msg.pose.covariance) };
      }
    }
  }
}

console.log(JSON.stringify({ topics, tf_static: tfStatic, tf: tfPairs, odom: lastOdom },
                           (_, v) => (typeof v === "bigint" ? Number(v) : v)));
process.exit(failed ? 1 : 0);
