// The replay's glTF files (crawl run --animate FILE.glb / FILE.gltf) through the Khronos
// glTF validator (gltf-validator from the build's npm tree): no errors, and the content
// expected (one animation on the morph weights, as many targets as frames); the .glb file's
// vertices at each frame (frame 0 plus target k) equal the HTML page's points of the same run
// (within the page's rounding, 0.05 mm), and its keyframe times the page's frame times.
// Usage: node tests/test_replay_gltf.mjs VIEWER_DIR PAGE.html FILE.glb|FILE.gltf...
// Exit 0: pass.
import { createRequire } from 'node:module';
import { readFileSync } from 'node:fs';
import { resolve, join } from 'node:path';

const [viewerDir, pagePath, ...files] = process.argv.slice(2);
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

// the .glb against the page
const html = readFileSync(pagePath, 'utf8');
const i0 = html.indexOf('id="kc-data">') + 'id="kc-data">'.length;
const page = JSON.parse(html.slice(i0, html.indexOf('</script>', i0)));
for (const f of files.filter((f) => f.endsWith('.glb'))) {
  const b = readFileSync(f), jl = b.readUInt32LE(12);
  const doc = JSON.parse(b.toString('utf8', 20, 20 + jl)), bin = 20 + jl + 8;
  const vec3 = (ai, q) => {
    const a = doc.accessors[ai], v = doc.bufferViews[a.bufferView];
    const o = bin + (v.byteOffset || 0) + (a.byteOffset || 0) + q * (v.byteStride || 12);
    return [b.readFloatLE(o), b.readFloatLE(o + 4), b.readFloatLE(o + 8)];
  };
  const prim = doc.meshes[0].primitives[0], K = prim.targets.length, np = doc.accessors[prim.attributes.POSITION].count;
  const F = page.frames, U = page.point_unit;
  check(K === F.length && np * 3 === F[0].p.length, `${f}: ${K} targets of ${np} points, as the page's ${F.length} frames of ${F[0].p.length / 3}`);
  let worst = 0;
  for (let k = 0; k < Math.min(K, F.length); k++)
    for (let q = 0; q < np; q++) {
      const p0 = vec3(prim.attributes.POSITION, q), d = vec3(prim.targets[k].POSITION, q);
      for (let c = 0; c < 3; c++) worst = Math.max(worst, Math.abs(p0[c] + d[c] - U * F[k].p[3 * q + c]));
    }
  check(worst <= 0.5 * U + 1e-3, `${f}: every frame's vertices within ${worst.toFixed(4)} mm of the page's`);
  const s = doc.animations[0].samplers[0], ta = doc.accessors[s.input], tv = doc.bufferViews[ta.bufferView];
  let tw = 0;
  for (let k = 0; k < ta.count; k++) tw = Math.max(tw, Math.abs(b.readFloatLE(bin + (tv.byteOffset || 0) + 4 * k) - F[k].t));
  check(ta.count === F.length && tw < 1e-4, `${f}: keyframes at the page's frame times (within ${tw.toExponential(1)} s)`);
}
process.exit(failures ? 1 : 0);
