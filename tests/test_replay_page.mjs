// The replay page (crawl run --animate FILE.html) in headless Chromium, networking off:
// loads it from file:// at two times (before and after the first stretch jump, phase II:
// read from the page's own frames), and checks that the page logged no console errors and
// requested nothing but itself, that both pictures are not blank, and that they differ
// where the robot moved (inside the robot's screen boxes at the two times).
// Usage: node tests/test_replay_page.mjs PAGE.html VIEWER_DIR [OUT_DIR]
//   VIEWER_DIR: the build's npm tree (build/viewer, with puppeteer-core); OUT_DIR: where the
//   two screenshots go (replay_before.png, replay_after.png), default: none written.
// Chromium: $CHROMIUM, else /usr/bin/chromium (Debian's chromium). Exit 0: pass, 1: fail.
import { createRequire } from 'node:module';
import { readFileSync } from 'node:fs';
import { resolve, join } from 'node:path';
import { pathToFileURL } from 'node:url';

const [pagePath, viewerDir, outDir] = process.argv.slice(2);
if (!pagePath || !viewerDir) {
  console.error('usage: node test_replay_page.mjs PAGE.html VIEWER_DIR [OUT_DIR]');
  process.exit(2);
}
const require = createRequire(join(resolve(viewerDir), 'package.json'));
const puppeteer = require('puppeteer-core');
let failures = 0;
function check(ok, what) {
  console.log((ok ? 'ok   ' : 'FAIL ') + what);
  if (!ok) failures++;
}

// the frames, as the page has them: the times before and after the first phase II jump
const html = readFileSync(pagePath, 'utf8');
const i0 = html.indexOf('id="kc-data">') + 'id="kc-data">'.length;
const data = JSON.parse(html.slice(i0, html.indexOf('</script>', i0)));
const F = data.frames;
const j = F.findIndex((f) => f.phase === 1);
let k = j;
while (k < F.length && F[k].phase === 1) k++;
check(j > 0 && k < F.length, 'the run has a stretch jump (phase II) with frames before and after it');
const tBefore = F[j - 1].t, tAfter = F[Math.min(k + 2, F.length - 1)].t;

const browser = await puppeteer.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
         '--enable-webgl', '--ignore-gpu-blocklist', '--disable-dev-shm-usage', '--proxy-server=127.0.0.1:9',
         '--host-resolver-rules=MAP * ~NOTFOUND', '--disable-background-networking'],
});
const url = pathToFileURL(resolve(pagePath)).href;
async function shot(t, name) {
  const page = await browser.newPage();
  await page.setViewport({ width: 1000, height: 560 });
  await page.setOfflineMode(true);
  const errors = [], requests = [];
  page.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warn') errors.push(m.type() + ': ' + m.text()); });
  page.on('pageerror', (e) => errors.push('pageerror: ' + e.message));
  page.on('request', (r) => { if (!r.url().startsWith(url.split('#')[0])) requests.push(r.url()); });
  await page.goto(url + '#t=' + t + '&follow=0', { waitUntil: 'load' });
  await page.waitForFunction('window.kcReady === true', { timeout: 90000 });
  // the WebGL canvas' pixels (preserveDrawingBuffer), grey levels
  const px = await page.evaluate(() => {
    const c = document.querySelector('#view canvas');
    const d = document.createElement('canvas');
    d.width = c.width; d.height = c.height;
    const x = d.getContext('2d');
    x.drawImage(c, 0, 0);
    const a = x.getImageData(0, 0, d.width, d.height).data, g = [];
    for (let i = 0; i < a.length; i += 4) g.push((a[i] + a[i + 1] + a[i + 2]) / 3);
    return { w: d.width, h: d.height, g, box: window.kcRobotBox(), gl: !!c.getContext('webgl2') };
  });
  if (outDir) await page.screenshot({ path: join(outDir, name) });
  check(errors.length === 0, `t = ${t} s: no console errors or warnings` + (errors.length ? ': ' + errors.join(' | ') : ''));
  check(requests.length === 0, `t = ${t} s: nothing requested but the page` + (requests.length ? ': ' + requests.join(' ') : ''));
  await page.close();
  return px;
}
const A = await shot(tBefore, 'replay_before.png');
const B = await shot(tAfter, 'replay_after.png');
await browser.close();

function stats(P) {
  let s = 0, s2 = 0, dark = 0;
  for (const v of P.g) { s += v; s2 += v * v; if (v < 200) dark++; }
  const m = s / P.g.length;
  return { sd: Math.sqrt(s2 / P.g.length - m * m), dark: dark / P.g.length };
}
for (const [P, name] of [[A, 'before'], [B, 'after']]) {
  const s = stats(P);
  check(s.sd > 10 && s.dark > 0.01, `${name} the jump: not blank (grey level sd ${s.sd.toFixed(1)}, ${(100 * s.dark).toFixed(1)} % drawn dark)`);
}
// where the pictures differ: inside the robot's screen boxes at the two times (grown by 6 px)
let diff = 0, inside = 0;
const inBox = (b, x, y) => x >= b[0] - 6 && x <= b[2] + 6 && y >= b[1] - 6 && y <= b[3] + 6;
for (let y = 0; y < A.h; y++)
  for (let x = 0; x < A.w; x++) {
    const q = y * A.w + x;
    if (Math.abs(A.g[q] - B.g[q]) > 24) {
      diff++;
      if (inBox(A.box, x, y) || inBox(B.box, x, y)) inside++;
    }
  }
check(diff > 0.002 * A.g.length, `the pictures differ (${diff} pixels of ${A.g.length})`);
check(inside >= 0.98 * diff, `they differ where the robot is (${(100 * inside / Math.max(diff, 1)).toFixed(1)} % of the changed pixels inside its screen boxes)`);
console.log(`times: ${tBefore} s (before the stretch jump), ${tAfter} s (after it)`);
process.exit(failures ? 1 : 0);
