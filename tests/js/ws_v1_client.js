// A foxglove.websocket.v1 viewer for the live_view test: Foxglove's own protocol client
// (@foxglove/ws-protocol) over the `ws` package. Usage: node ws_v1_client.js URL TOPIC...
// Prints one JSON line per event: {"event": "serverInfo" | "advertise" | "subscribed" |
// "message" | "error" | "close", ...}; a JSON channel's message carries its parsed data.
// Subscribes to each TOPIC once it is advertised; exits when stdin closes.
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");

const [url, ...wanted] = process.argv.slice(2);
const print = (event) => process.stdout.write(JSON.stringify(event) + "\n");
const client = new FoxgloveClient({
  ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
});
const channels = new Map(); // subscription id -> channel
const decoder = new TextDecoder();

client.on("serverInfo", (info) => print({ event: "serverInfo", name: info.name,
  capabilities: info.capabilities }));
client.on("advertise", (advertised) => {
  print({ event: "advertise", channels: advertised });
  for (const channel of advertised) {
    if (wanted.includes(channel.topic)) {
      channels.set(client.subscribe(channel.id), channel);
      print({ event: "subscribed", topic: channel.topic });
    }
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const channel = channels.get(subscriptionId);
  const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
  print({ event: "message", topic: channel.topic, logTime: timestamp.toString(),
    data: channel.encoding === "json" ? JSON.parse(decoder.decode(bytes)) : null,
    size: bytes.length });
});
client.on("error", (error) => print({ event: "error", message: String(error) }));
client.on("close", () => { print({ event: "close" }); process.exit(0); });
process.stdin.on("end", () => { client.close(); process.exit(0); });
process.stdin.resume();
