// Runs the Khronos glTF validator (npm package gltf-validator) on a .glb/.gltf:
//   node validate_gltf.js <folder with node_modules/gltf-validator> <file>
// Prints "errors N warnings N infos N hints N" and every error and warning; exits 1 on errors.
const fs = require('fs');
const path = require('path');
const validator = require(path.join(path.resolve(process.argv[2]), 'node_modules', 'gltf-validator'));
const file = process.argv[3];
validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {uri: path.basename(file), maxIssues: 100})
    .then((report) => {
      const issues = report.issues;
      console.log(`${file}: errors ${issues.numErrors} warnings ${issues.numWarnings} infos ${issues.numInfos} ` +
                  `hints ${issues.numHints}`);
      for (const m of issues.messages)
        if (m.severity <= 1) console.log(`  ${m.severity === 0 ? 'error' : 'warning'} ${m.code} ${m.pointer || ''}: ${m.message}`);
      process.exit(issues.numErrors > 0 ? 1 : 0);
    })
    .catch((error) => {
      console.log(`${file}: the validator could not read it: ${error}`);
      process.exit(2);
    });
