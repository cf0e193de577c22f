#!/usr/bin/env node
// Runs the Khronos glTF validator on one .gltf/.glb file, prints its report as JSON, and exits
// non-zero when the report has errors (1) or the file cannot be read or validated (2).
//
// Usage: node validate.js FILE
'use strict';

const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

async function main() {
  const file = process.argv[2];
  if (!file) {
    console.error('usage: node validate.js FILE');
    return 2;
  }
  const bytes = new Uint8Array(fs.readFileSync(file));
  const dir = path.dirname(file);
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,
    // External resources (a .bin next to a .gltf) are read from the file's folder.
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        fs.readFile(path.join(dir, decodeURIComponent(uri)), (err, data) =>
          err ? reject(err.toString()) : resolve(new Uint8Array(data)));
      }),
  });
  console.log(JSON.stringify(report, null, 2));
  const n = report.issues;
  console.error(`${file}: ${n.numErrors} errors, ${n.numWarnings} warnings, ${n.numInfos} infos, ${n.numHints} hints`);
  return n.numErrors > 0 ? 1 : 0;
}

main().then(
  (code) => process.exit(code),
  (err) => {
    console.error(`validation failed: ${err}`);
    process.exit(2);
  },
);
