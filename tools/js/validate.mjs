// Runs the Khronos glTF-Validator on each file given and prints one JSON
// object per line: {"file", "numErrors", "numWarnings", "numInfos",
// "numHints", "issues": [[severity, code, pointer, message], ...]}.
// External resources (.bin) are loaded from beside the file.
// Exit code 0 when every file could be validated (whatever it reports).
//
//   node tools/js/validate.mjs FILE.glb FILE.gltf ...

import { readFile } from 'node:fs/promises';
import path from 'node:path';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
const validator = require('gltf-validator');

const severity = ['error', 'warning', 'info', 'hint'];

let failed = false;
for (const file of process.argv.slice(2)) {
  try {
    const bytes = new Uint8Array(await readFile(file));
    const report = await validator.validateBytes(bytes, {
      uri: path.basename(file),
      maxIssues: 0,
      writeTimestamp: false,
      externalResourceFunction: (uri) =>
        readFile(path.resolve(path.dirname(file), decodeURIComponent(uri))).then((b) => new Uint8Array(b)),
    });
    const i = report.issues;
    console.log(JSON.stringify({
      file,
      validator: report.validatorVersion,
      numErrors: i.numErrors,
      numWarnings: i.numWarnings,
      numInfos: i.numInfos,
      numHints: i.numHints,
      issues: i.messages.map((m) => [severity[m.severity] ?? m.severity, m.code, m.pointer ?? '', m.message]),
    }));
  } catch (e) {
    failed = true;
    console.log(JSON.stringify({ file, failure: String(e) }));
  }
}
process.exit(failed ? 1 : 0);
