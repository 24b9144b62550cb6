// A TCP proxy on loopback that counts the bytes each way: what a page loaded through it
// receives on the wire (HTTP, WebSocket frames after permessage-deflate, all of it), for
// the streaming figures (docs/performance.md "Streaming to a classroom").
//   const p = await countingProxy();  p.target = serverPort;  page.goto(`http://127.0.0.1:${p.port}/`)
//   p.down  bytes server → client so far;  p.up  client → server;  p.close()
import { createServer, connect } from "node:net";

export function countingProxy() {
  const sockets = new Set();
  const proxy = { port: 0, target: 0, down: 0, up: 0 };
  const server = createServer((client) => {
    const upstream = connect(proxy.target, "127.0.0.1");
    for (const s of [client, upstream]) {
      sockets.add(s);
      s.on("close", () => sockets.delete(s));
      s.on("error", () => { client.destroy(); upstream.destroy(); });
    }
    upstream.on("data", (d) => { proxy.down += d.length; });
    client.on("data", (d) => { proxy.up += d.length; });
    client.pipe(upstream);
    upstream.pipe(client);
  });
  proxy.close = () => { for (const s of sockets) s.destroy(); server.close(); };
  return new Promise((done) => server.listen(0, "127.0.0.1", () => { proxy.port = server.address().port; done(proxy); }));
}
