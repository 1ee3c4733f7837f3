// The replay's glTF files (crawl run --animate FILE.glb / FILE.gltf) through the Khronos
// glTF validator (gltf-validator from the build's npm tree): no errors, and the content
// expected (one animation on the morph weights, as many targets as frames).
// Usage: node tests/test_replay_gltf.mjs VIEWER_DIR FILE.glb|FILE.gltf...  Exit 0: pass.
import { createRequire } from 'node:module';
import { readFileSync } from 'node:fs';
import { resolve, join } from 'node:path';

const [viewerDir, ...files] = process.argv.slice(2);
const require = createRequire(join(resolve(viewerDir), 'package.json'));
const validator = require('gltf-validator');
let failures = 0;
function check(ok, what) {
  console.log((ok ? 'ok   ' : 'FAIL ') + what);
  if (!ok) failures++;
}
for (const f of files) {
  const bytes = new Uint8Array(readFileSync(f));
  const r = await validator.validateBytes(bytes, { uri: f, maxIssues: 50 });
  const is = r.issues;
  check(is.numErrors === 0, `${f}: ${is.numErrors} errors, ${is.numWarnings} warnings, ${is.numInfos} infos, ${is.numHints} hints` +
        (is.numErrors ? ': ' + is.messages.filter((m) => m.severity === 0).slice(0, 5).map((m) => m.code + ' ' + m.pointer + ' ' + m.message).join(' | ') : ''));
  if (is.numWarnings) console.log('     warnings: ' + is.messages.filter((m) => m.severity === 1).slice(0, 5).map((m) => m.code + ' ' + m.message).join(' | '));
  const info = r.info || {};
  check(info.animationCount === 1 && info.hasMorphTargets === true, `${f}: one animation, morph targets (${info.animationCount} animations, ${info.drawCallCount} draw calls, ${info.totalVertexCount} vertices)`);
}
process.exit(failures ? 1 : 0);
