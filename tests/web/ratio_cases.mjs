// The one table of ratio cases (tests/ratio_cases.json, written by `python -m kimono_lab.ratio_cases`):
// each row a database, one input pose and the distances and ratios the Python core's reference gives.
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
export const rows = JSON.parse(fs.readFileSync(path.join(here, "..", "ratio_cases.json"), "utf8")).rows;

// A row's database in the glTF extras schema (kimono_lab.ratio_cases.schema_of): each example's
// morph target is its index.
export function schemaOf(row) {
  return {
    schema: "kimono-database", version: 1, mode: row.mode, fallback: row.fallback, rotation_order: "wxyz",
    joints: row.joints.map((j) => ({ ...j, distance: row.distance })),
    targets: row.examples.map((e, morph) => ({ name: e.name, joint: e.joint, morph, rotation: e.rotation })),
  };
}

// The rows grouped by database: {mode, fallback, distance, schema, frames: [{name, rotations, distances, ratios}]}.
export const cases = (() => {
  const byDatabase = new Map();
  for (const row of rows) {
    const schema = schemaOf(row);
    const key = JSON.stringify(schema);
    if (!byDatabase.has(key)) byDatabase.set(key, { mode: row.mode, fallback: row.fallback, distance: row.distance, schema, frames: [] });
    byDatabase.get(key).frames.push({ name: row.name, rotations: row.rotations, distances: row.distances, ratios: row.ratios });
  }
  return [...byDatabase.values()];
})();
