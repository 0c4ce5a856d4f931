// Validates a glTF binary (.glb) or JSON (.gltf) file with the Khronos glTF validator:
//   node test/validate_gltf.mjs FILE.glb
// Prints the counts of errors and warnings and every error's code and message; exits 1 when the file
// has errors or cannot be read or parsed, 0 otherwise.
import { readFileSync } from "node:fs";
import { basename } from "node:path";
import * as validator from "gltf-validator";

const kSeverityError = 0;  // the validator's severities: 0 error, 1 warning, 2 info, 3 hint

function fail(message) {
  console.error(`validate_gltf: ${message}`);
  process.exit(1);
}

function readAsset(path) {
  try {
    return new Uint8Array(readFileSync(path));
  } catch (e) {
    fail(`${path}: cannot read: ${e.message}`);
  }
}

async function main() {
  const path = process.argv[2];
  if (!path || process.argv.length > 3) {
    console.error("usage: node test/validate_gltf.mjs FILE.glb");
    process.exit(2);
  }
  const bytes = readAsset(path);
  let report;
  try {
    // A .glb references no external files; a .gltf that does gets them refused, which the
    // validator reports as an issue rather than loading anything.
    report = await validator.validateBytes(bytes, {
      uri: basename(path),
      maxIssues: 1000,
      externalResourceFunction: (uri) => Promise.reject(new Error(`external resource ${uri} not loaded`)),
    });
  } catch (e) {
    fail(`${path}: not a glTF asset: ${e && e.message ? e.message : e}`);
  }
  const issues = report.issues;
  console.log(`${path}: ${issues.numErrors} errors, ${issues.numWarnings} warnings, ${issues.numInfos} infos`);
  for (const m of issues.messages) {
    if (m.severity === kSeverityError) console.log(`  error ${m.code}: ${m.message}${m.pointer ? ` (${m.pointer})` : ""}`);
  }
  process.exit(issues.numErrors > 0 ? 1 : 0);
}

main();
