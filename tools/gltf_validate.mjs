// Validate glTF files with the Khronos glTF-Validator (npm package gltf-validator) and print one
// JSON report per file on stdout: node tools/gltf_validate.mjs FILE...
// The package is looked up in NODE_PATH or in the virtualenv's node_modules (make tools).
import { readFile } from "node:fs/promises";
import { createRequire } from "node:module";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const require = createRequire(path.join(here, "..", ".venv", "node_modules", "x.js"));
const validator = require("gltf-validator");

const reports = [];
for (const file of process.argv.slice(2)) {
  const data = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(data, {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: (uri) => readFile(path.resolve(path.dirname(file), decodeURIComponent(uri))),
  });
  reports.push({ file, ...report });
}
console.log(JSON.stringify(reports, null, 1));
