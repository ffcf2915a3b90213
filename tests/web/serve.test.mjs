// The viewer's server (web/serve.mjs) on a folder made here: it serves the folder's files and a
// mounted folder's, and refuses dotfiles, ".." in any spelling, symlinks that lead out, other
// hosts and other methods. Loopback only; every request has a time-out.
import { after, before, test } from "node:test";
import assert from "node:assert/strict";
import fs from "node:fs";
import http from "node:http";
import os from "node:os";
import path from "node:path";
import { startViewerServer } from "../../web/serve.mjs";

const LIMIT = { timeout: 30_000 };
let base;
let server;
let port;

function write(file, text) {
  fs.mkdirSync(path.dirname(file), { recursive: true });
  fs.writeFileSync(file, text);
}

before(async () => {
  base = fs.mkdtempSync(path.join(os.tmpdir(), "kimono-serve-"));
  const root = path.join(base, "web");
  const data = path.join(base, "data");
  write(path.join(root, "index.html"), "<!doctype html>the index");
  write(path.join(root, "app.js"), "export const app = 1;");
  write(path.join(root, "sub", "page.txt"), "a page");
  write(path.join(root, ".secret"), "SECRET-DOT");
  write(path.join(root, "sub", ".hidden"), "SECRET-HIDDEN");
  write(path.join(root, ".git", "config"), "SECRET-GIT");
  write(path.join(base, "outside", "secret.txt"), "SECRET-OUTSIDE");
  write(path.join(data, "kimono.glb"), "glTF");
  fs.symlinkSync(path.join(base, "outside", "secret.txt"), path.join(root, "link-out.txt"));
  fs.symlinkSync(path.join(base, "outside"), path.join(root, "folder-out"));
  fs.symlinkSync(path.join(root, "app.js"), path.join(root, "link-in.js"));
  fs.symlinkSync(path.join(root, ".secret"), path.join(root, "link-to-dot.txt"));
  fs.symlinkSync(path.join(base, "outside", "secret.txt"), path.join(data, "out.glb"));
  server = await startViewerServer({ root, mounts: { data } });
  port = server.address().port;
});

after(() => {
  server?.closeAllConnections();
  server?.close();
  if (base) fs.rmSync(base, { recursive: true, force: true });
});

// One request with the path sent as written (no client-side normalisation).
function get(target, { method = "GET", host } = {}) {
  return new Promise((resolve, reject) => {
    const request = http.request({ host: "127.0.0.1", port, path: target, method, timeout: 5000,
                                   headers: { host: host ?? `127.0.0.1:${port}` } }, (response) => {
      let body = "";
      response.setEncoding("utf8");
      response.on("data", (chunk) => { body += chunk; });
      response.on("end", () => resolve({ status: response.statusCode, headers: response.headers, body }));
    });
    request.on("timeout", () => request.destroy(new Error(`${target}: no answer in 5 s`)));
    request.on("error", reject);
    request.end();
  });
}

test("bound to the loopback interface only", () => {
  assert.equal(server.address().address, "127.0.0.1");
});

test("the folder's files are served, with their types and sizes", LIMIT, async () => {
  const index = await get("/");
  assert.equal(index.status, 200);
  assert.match(index.body, /the index/);
  assert.match(index.headers["content-type"], /^text\/html/);
  const app = await get("/app.js?v=1");
  assert.equal(app.status, 200);
  assert.match(app.headers["content-type"], /^text\/javascript/);
  assert.equal(Number(app.headers["content-length"]), "export const app = 1;".length);
  assert.equal((await get("/sub/page.txt")).body, "a page");
  assert.equal((await get("/link-in.js")).status, 200, "a symlink inside the folder is followed");
  const glb = await get("/data/kimono.glb");
  assert.equal(glb.status, 200);
  assert.equal(glb.headers["content-type"], "model/gltf-binary");
  const head = await get("/app.js", { method: "HEAD" });
  assert.equal(head.status, 200);
  assert.equal(head.body, "");
  assert.equal((await get("/localhost-too", { host: `localhost:${port}` })).status, 404);
});

test("dotfiles, '..', symlinks out, other hosts and methods are refused", LIMIT, async () => {
  const refused = {
    "/.secret": 403, "/sub/.hidden": 403, "/.git/config": 403, "/%2egit/config": 403, "/link-to-dot.txt": 403,
    "/link-out.txt": 403, "/folder-out/secret.txt": 403, "/data/out.glb": 403,
    "/../outside/secret.txt": 403, "/sub/../../outside/secret.txt": 403, "/%2e%2e/outside/secret.txt": 403,
    "/%2E%2E/%2E%2E/outside/secret.txt": 403, "/data/../../outside/secret.txt": 403,
    "/sub/..%2f..%2foutside%2fsecret.txt": 400, "/..%5c..%5coutside%5csecret.txt": 400, "/app.js%00.png": 400,
    "/%zz": 400, "/missing.js": 404, "/sub/": 404, "/sub": 404,
  };
  for (const [target, status] of Object.entries(refused)) {
    const answer = await get(target);
    assert.equal(answer.status, status, `${target}: ${answer.status} ${answer.body}`);
    assert.doesNotMatch(answer.body, /SECRET/, target);
  }
  assert.equal((await get("/", { host: "attacker.example" })).status, 403);
  assert.equal((await get("/", { host: `127.0.0.1.attacker.example:${port}` })).status, 403);
  const post = await get("/app.js", { method: "POST" });
  assert.equal(post.status, 405);
  assert.equal(post.headers.allow, "GET, HEAD");
});
