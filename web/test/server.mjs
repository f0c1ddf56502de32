// A tiny static file server for the browser tests and the demo (node:http, no dependency).
//
//   import { startServer } from './server.mjs';
//   const server = await startServer({ root: webDir, mounts: { '/inputs/': tempDir } });
//   server.url   // 'http://127.0.0.1:PORT/'
//   await server.close();
//
// Or from a shell, to look at the demo: `node web/test/server.mjs [port]`, then open
// http://127.0.0.1:PORT/demo/ . It listens on 127.0.0.1 only, serves GET and HEAD of files under
// `root` (and of each mount), refuses paths that leave them, and never lists directories
// (a directory serves its index.html).
import { createReadStream, statSync } from 'node:fs';
import { createServer } from 'node:http';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const types = {
  '.html': 'text/html; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.json': 'application/json; charset=utf-8',
  '.wasm': 'application/wasm',
  '.glb': 'model/gltf-binary',
  '.gltf': 'model/gltf+json',
  '.bin': 'application/octet-stream',
  '.png': 'image/png',
  '.css': 'text/css; charset=utf-8',
  '.txt': 'text/plain; charset=utf-8',
};

// The file a URL path names, or null when it lies outside every served folder.
function resolve(urlPath, root, mounts) {
  let decoded;
  try {
    decoded = decodeURIComponent(urlPath);
  } catch {
    return null;
  }
  if (decoded.includes('\0')) return null;
  for (const [prefix, dir] of Object.entries(mounts))
    if (decoded.startsWith(prefix)) return inside(dir, decoded.slice(prefix.length));
  return inside(root, decoded);
}

function inside(dir, rel) {
  const base = path.resolve(dir);
  const file = path.resolve(base, '.' + path.posix.normalize('/' + rel));
  return file === base || file.startsWith(base + path.sep) ? file : null;
}

export function startServer({ root, mounts = {}, port = 0 } = {}) {
  const server = createServer((req, res) => {
    if (req.method !== 'GET' && req.method !== 'HEAD') {
      res.writeHead(405, { Allow: 'GET, HEAD' }).end();
      return;
    }
    const url = new URL(req.url, 'http://localhost');
    let file = resolve(url.pathname, root, mounts);
    let stat = null;
    try {
      if (file) stat = statSync(file);
      if (stat && stat.isDirectory()) {
        file = path.join(file, 'index.html');
        stat = statSync(file);
      }
    } catch {
      stat = null;
    }
    if (!file || !stat || !stat.isFile()) {
      res.writeHead(404, { 'Content-Type': 'text/plain' }).end('not found\n');
      return;
    }
    res.writeHead(200, {
      'Content-Type': types[path.extname(file).toLowerCase()] || 'application/octet-stream',
      'Content-Length': stat.size,
      'Cache-Control': 'no-store',
    });
    if (req.method === 'HEAD') res.end();
    else createReadStream(file).pipe(res);
  });
  return new Promise((ok, fail) => {
    server.once('error', fail);
    server.listen(port, '127.0.0.1', () => {
      const { port: p } = server.address();
      ok({ url: `http://127.0.0.1:${p}/`, port: p, close: () => new Promise((done) => server.close(done)) });
    });
  });
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
  const s = await startServer({ root, port: Number(process.argv[2] || 8080) });
  console.log(`serving ${root} at ${s.url} (demo: ${s.url}demo/); Ctrl-C stops`);
}
