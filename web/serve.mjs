// The web viewer's server, for `make web` and the browser tests: serves the files of web/ (and
// of any folder mounted under a prefix) to this machine only.
//
//   node web/serve.mjs [--port 8000] [--mount PREFIX=FOLDER ...] [--quiet]
//
// Its rules, so that a page or a link cannot read anything else on the machine:
// - bound to 127.0.0.1, and it answers only requests addressed to 127.0.0.1 or localhost (a
//   page elsewhere that renames itself to this address, DNS rebinding, is refused);
// - GET and HEAD only;
// - a file under its folder and nowhere else: no ".." and no name starting with "." (no
//   dotfiles or dot folders such as .git), no symlink that leads out of the folder (symlinks
//   inside it are followed), regular files only (no device, no FIFO), no folder listings (a
//   folder serves its index.html or nothing).
// Refused requests are answered 403 (400 for a path that is not one), missing files 404, and
// each is logged on stderr unless --quiet.
import fs from "node:fs";
import http from "node:http";
import path from "node:path";
import { fileURLToPath } from "node:url";

export const HOST = "127.0.0.1";
const HERE = path.dirname(fileURLToPath(import.meta.url));

const TYPES = {
  ".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8", ".mjs": "text/javascript; charset=utf-8",
  ".css": "text/css; charset=utf-8", ".json": "application/json", ".map": "application/json", ".txt": "text/plain; charset=utf-8",
  ".md": "text/plain; charset=utf-8", ".glb": "model/gltf-binary", ".gltf": "model/gltf+json", ".bin": "application/octet-stream",
  ".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".webp": "image/webp", ".ktx2": "image/ktx2",
  ".svg": "image/svg+xml", ".ico": "image/x-icon", ".wasm": "application/wasm",
};

class Refusal extends Error {
  constructor(status, reason) {
    super(reason);
    this.status = status;
  }
}

function inside(folder, real) {
  return real === folder || real.startsWith(folder.endsWith(path.sep) ? folder : folder + path.sep);
}

// The request's path as decoded segments, every one checked; no URL parser's normalisation is
// relied on (it would resolve "%2e%2e" before the check could see it).
function segments(target) {
  if (typeof target !== "string" || !target.startsWith("/")) throw new Refusal(400, "not a path");
  const raw = target.split(/[?#]/, 1)[0];
  const out = [];
  for (const part of raw.split("/")) {
    if (!part) continue;
    let name;
    try {
      name = decodeURIComponent(part);
    } catch {
      throw new Refusal(400, "a path that does not decode");
    }
    if (/[/\\\0]/.test(name)) throw new Refusal(400, "a slash, backslash or NUL inside a name");
    if (name.startsWith(".")) throw new Refusal(403, "a name starting with '.' (a dotfile, '.' or '..')");
    out.push(name);
  }
  return out;
}

// The real path of a file to serve, or a Refusal.
async function locate(roots, names) {
  let folder = roots.get("");
  let rest = names;
  if (names.length && roots.has(names[0])) {
    folder = roots.get(names[0]);
    rest = names.slice(1);
  }
  let real;
  try {
    real = await fs.promises.realpath(path.join(folder, ...rest));
  } catch {
    throw new Refusal(404, "no such file");
  }
  if (!inside(folder, real)) throw new Refusal(403, "a symlink that leads out of the served folder");
  if (path.relative(folder, real).split(path.sep).some((name) => name.startsWith("."))) {
    throw new Refusal(403, "a symlink to a dotfile");
  }
  let stat = await fs.promises.stat(real);
  if (stat.isDirectory()) {
    const index = path.join(real, "index.html");
    try {
      real = await fs.promises.realpath(index);
    } catch {
      throw new Refusal(404, "a folder without index.html (folders are not listed)");
    }
    if (!inside(folder, real)) throw new Refusal(403, "a symlink that leads out of the served folder");
    stat = await fs.promises.stat(real);
  }
  if (!stat.isFile()) throw new Refusal(403, "not a regular file");
  return { real, size: stat.size };
}

// A server (not yet listening) for `root` and `mounts` ({prefix: folder}); `log(line)` is told
// each refused or failed request.
export function createViewerServer({ root = HERE, mounts = {}, log = () => {} } = {}) {
  const roots = new Map([["", fs.realpathSync(root)]]);
  for (const [prefix, folder] of Object.entries(mounts)) {
    if (!prefix || prefix.startsWith(".") || /[/\\\0]/.test(prefix)) throw new Error(`--mount ${prefix}: not a name for a prefix`);
    roots.set(prefix, fs.realpathSync(folder));
  }
  const server = http.createServer(async (request, response) => {
    const refuse = (status, reason) => {
      log(`${status} ${request.method} ${String(request.url).slice(0, 200)}: ${reason}`);
      response.writeHead(status, { "Content-Type": "text/plain; charset=utf-8", "X-Content-Type-Options": "nosniff" });
      response.end(`${status}: ${reason}\n`);
    };
    try {
      const port = server.address()?.port;
      if (![`${HOST}:${port}`, `localhost:${port}`].includes(request.headers.host)) {
        throw new Refusal(403, `only requests to http://${HOST}:${port}/ or http://localhost:${port}/ are served`);
      }
      if (request.method !== "GET" && request.method !== "HEAD") {
        response.setHeader("Allow", "GET, HEAD");
        throw new Refusal(405, "only GET and HEAD");
      }
      const { real, size } = await locate(roots, segments(request.url));
      response.writeHead(200, {
        "Content-Type": TYPES[path.extname(real).toLowerCase()] ?? "application/octet-stream",
        "Content-Length": size,  // lets the page show how much of a file has come
        "Cache-Control": "no-store",  // a file exported again is what the next load shows
        "X-Content-Type-Options": "nosniff",
        "Cross-Origin-Resource-Policy": "same-origin",  // no other site embeds these files
        "Referrer-Policy": "no-referrer",
      });
      if (request.method === "HEAD") {
        response.end();
        return;
      }
      const stream = fs.createReadStream(real);
      stream.on("error", () => response.destroy());
      stream.pipe(response);
    } catch (error) {
      if (error instanceof Refusal) refuse(error.status, error.message);
      else refuse(500, "the file could not be read");
    }
  });
  // A browser reuses a connection for the next file: kept open longer than Node's 5 s default,
  // so that a request sent as the server closes an idle connection does not fail mid-load.
  server.keepAliveTimeout = 65_000;
  server.headersTimeout = 66_000;
  return server;
}

// createViewerServer listening on 127.0.0.1 (port 0: any free port); resolves to the server.
export function startViewerServer({ port = 0, ...options } = {}) {
  const server = createViewerServer(options);
  return new Promise((resolve, reject) => {
    server.once("error", reject);
    server.listen(port, HOST, () => {
      server.off("error", reject);
      resolve(server);
    });
  });
}

function usage(message) {
  process.stderr.write(`serve.mjs: ${message}\n`);
  process.exit(2);
}

async function main(args) {
  let port = 8000;
  let quiet = false;
  const mounts = {};
  for (let i = 0; i < args.length; i++) {
    const arg = args[i];
    if (arg === "--port") {
      port = Number(args[++i]);
      if (!Number.isInteger(port) || port < 0 || port > 65535) usage(`--port: a port from 0 to 65535 is needed, got ${args[i]}`);
    } else if (arg === "--mount") {
      const [prefix, folder] = String(args[++i]).split(/=(.*)/s);
      if (!folder || !fs.existsSync(folder) || !fs.statSync(folder).isDirectory()) usage(`--mount: PREFIX=FOLDER with a folder is needed`);
      mounts[prefix] = folder;
    } else if (arg === "--quiet") {
      quiet = true;
    } else {
      usage(`unknown argument ${arg.slice(0, 60)} (usage: node web/serve.mjs [--port 8000] [--mount PREFIX=FOLDER] [--quiet])`);
    }
  }
  const log = quiet ? () => {} : (line) => process.stderr.write(`${line}\n`);
  let server;
  try {
    server = await startViewerServer({ port, mounts, log });
  } catch (error) {
    process.stderr.write(`serve.mjs: cannot serve on ${HOST}:${port}: ${error.code ?? error.message}\n`);
    process.exit(1);
  }
  process.stdout.write(`the viewer: http://${HOST}:${server.address().port}/ (Ctrl-C stops)\n`);
  // close() waits for open connections, and a browser keeps one alive: end those too.
  const stop = () => {
    server.close(() => process.exit(0));
    server.closeAllConnections();
  };
  process.once("SIGINT", stop);
  process.once("SIGTERM", stop);
}

if (process.argv[1] && fs.realpathSync(process.argv[1]) === fs.realpathSync(fileURLToPath(import.meta.url))) {
  main(process.argv.slice(2));
}
