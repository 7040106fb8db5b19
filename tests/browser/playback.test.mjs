// The 3D playback page as a person sees it: headless Chromium (Debian's
// /usr/bin/chromium, or $CHROMIUM) driven by playwright-core, on pages the
// master binary built from these sources writes (`cargo xtask test` builds
// it first; $MASTER overrides target/release/master).
//
// Checks: the page loads without console errors; the scene holds one body
// per element and one wheel per wheel the elements have (the paper's
// single-axle cart: two); the frame drawn at t = 0 and at the end differ
// (the unit moved); the slider moves the unit to the recorded pose; play
// advances the time. Prints the page size and the frame rates; saves the
// screenshots docs/seed000.md shows as Fig. 3.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, statSync, mkdirSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve, dirname } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const master = process.env.MASTER ?? join(root, 'target/release/master');
const out = mkdtempSync(join(tmpdir(), 'playback-'));
const figures = join(root, 'docs/seed000');

// the flags Chromium needs on a machine with no network and no GPU
const FLAGS = ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync'];

let browser;
const pages = {};

function runMaster(args) {
  return execFileSync(master, args, { cwd: root, encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
}

// one column of a results CSV at the first row with time >= t
function csvValue(csv, column, t) {
  const lines = readFileSync(csv, 'utf8').trim().split('\n');
  const header = lines[0].split(',');
  const k = header.indexOf(column);
  assert.ok(k > 0, `no ${column} in ${csv}`);
  for (const line of lines.slice(1)) {
    const cells = line.split(',');
    if (Number(cells[0]) >= t - 1e-9) return Number(cells[k]);
  }
  return NaN;
}

before(async () => {
  // seed 000's unit for 100 s (the size the docs quote), and the paper's
  // single-axle cart for 20 s
  for (const [name, layout, stop] of [
    ['unit', 'layouts/tractor-hopper-seeder.xml', 100],
    ['single', 'layouts/tractor-hopper-seeder-single-axle.xml', 20],
  ]) {
    const csv = join(out, `${name}.csv`);
    const html = join(out, `${name}.html`);
    runMaster(['run', layout, '--stop', String(stop), '--out', csv, '--animate', html, '-q']);
    pages[name] = { csv, html, bytes: statSync(html).size };
  }
  browser = await chromium.launch({ executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium', args: FLAGS });
});

after(async () => {
  await browser?.close();
  // the runs' CSVs and pages (25 MB) are the test's own; the screenshots
  // it keeps are written to docs/seed000
  rmSync(out, { recursive: true, force: true });
});

// open a page; collect console errors and uncaught exceptions
async function open(name) {
  const page = await browser.newPage({ viewport: { width: 1280, height: 720 } });
  const errors = [];
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(m.text());
  });
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(pathToFileURL(pages[name].html).href);
  await page.waitForFunction(() => document.body.dataset.ready === 'true' || !document.getElementById('fail').hidden,
    null, { timeout: 30000 });
  const fail = await page.locator('#fail').textContent();
  assert.equal(fail, '', `the page says: ${fail}`);
  return { page, errors };
}

// the drawn canvas, 1 pixel in 16 (luminance), for comparisons
async function pixels(page) {
  return page.evaluate(() => {
    const src = document.querySelector('#view canvas');
    const c = document.createElement('canvas');
    c.width = src.width / 4;
    c.height = src.height / 4;
    const g = c.getContext('2d');
    g.drawImage(src, 0, 0, c.width, c.height);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    const lum = [];
    for (let i = 0; i < d.length; i += 4) lum.push(d[i] + d[i + 1] + d[i + 2]);
    return lum;
  });
}

function differing(a, b) {
  let n = 0;
  for (let i = 0; i < a.length; i++) if (Math.abs(a[i] - b[i]) > 24) n++;
  return n / a.length;
}

test('seed 000 unit: loads, right bodies and wheels, moves, slider, play; Fig. 3', async () => {
  const { page, errors } = await open('unit');
  const counts = await page.evaluate(() => ({
    bodies: playback.count('body'),
    wheels: playback.count('wheel'),
    hinges: playback.count('hinge'),
    frames: playback.frames,
    end: playback.times[playback.frames - 1],
  }));
  assert.deepEqual(counts, { bodies: 3, wheels: 12, hinges: 2, frames: 2501, end: 100 });

  // a fixed camera (follow off) at the start's view: t = 0 against the end
  await page.evaluate(() => {
    playback.setTime(0);
    playback.home();
    playback.view(playback.camera(), playback.target(), false);
  });
  const start = await pixels(page);
  const x0 = (await page.evaluate(() => playback.bodyPosition('tractor')))[0];
  await page.evaluate(() => playback.setTime(100));
  const end = await pixels(page);
  const x1 = (await page.evaluate(() => playback.bodyPosition('tractor')))[0];
  const changed = differing(start, end);
  console.log(`frame at t = 0 vs t = 100 s: ${(100 * changed).toFixed(1)} % of the pixels differ; tractor x ${x0.toFixed(2)} -> ${x1.toFixed(2)} m`);
  assert.ok(changed > 0.02, 'the drawn frames at the start and the end differ');
  assert.ok(Math.abs(x1 - csvValue(pages.unit.csv, 'tractor.x', 100)) < 1e-3);
  assert.ok(Math.abs(x0 - csvValue(pages.unit.csv, 'tractor.x', 0)) < 1e-3);

  // the slider, camera still fixed on the start: frame 250 is t = 10 s,
  // where the tractor is where the CSV has it, ~20 m on
  await page.evaluate(() => playback.setTime(0));
  const atStart = await pixels(page);
  await page.locator('#slider').fill('250');
  const state = await page.evaluate(() => ({ t: playback.time(), x: playback.bodyPosition('tractor')[0], label: document.getElementById('clock').textContent }));
  assert.equal(state.t, 10);
  assert.ok(Math.abs(state.x - csvValue(pages.unit.csv, 'tractor.x', 10)) < 1e-3, `tractor at ${state.x}`);
  assert.match(state.label, /t = 10\.00 s/);
  await page.waitForTimeout(100);
  const moved = differing(atStart, await pixels(page));
  console.log(`slider to t = 10 s: ${(100 * moved).toFixed(1)} % of the pixels differ`);
  assert.ok(moved > 0.02, 'the slider moved the unit on the screen');

  // play: the button starts the clock, which runs at the chosen rate (10x)
  await page.selectOption('#rate', '10');
  await page.locator('#slider').fill('0');
  await page.locator('#play').click();
  await page.waitForTimeout(300);
  await page.locator('#play').click();
  assert.ok(await page.evaluate(() => playback.time()) > 0, 'play moved the time on');
  const t0 = await page.evaluate(() => ({ t: playback.time(), wall: performance.now(), drawn: playback.drawn() }));
  await page.evaluate(() => playback.play());
  await page.waitForTimeout(2000);
  const t1 = await page.evaluate(() => {
    playback.pause();
    return { t: playback.time(), wall: performance.now(), drawn: playback.drawn() };
  });
  const wall = (t1.wall - t0.wall) / 1000;
  const rate = (t1.t - t0.t) / wall;
  const fps = (t1.drawn - t0.drawn) / wall;
  console.log(`playing at 10x: ${rate.toFixed(2)} simulated s per s; ${fps.toFixed(1)} frames drawn per second (headless Chromium, software WebGL)`);
  // one display frame of lag at the start, at the drawn frame rate
  assert.ok(rate > 7 && rate < 10.5, `played at ${rate}x`);

  // the cost of a frame: the page's own work (pose every body, wheel and
  // link, submit the draw), then the same waiting until it is drawn
  const cost = await page.evaluate(() => {
    const at = (k) => (k * 100) / 60;
    let t0 = performance.now();
    for (let k = 0; k < 60; k++) playback.setTime(at(k));
    const js = (performance.now() - t0) / 60;
    playback.finish();
    t0 = performance.now();
    for (let k = 0; k < 60; k++) {
      playback.setTime(at(k));
      playback.finish();
    }
    return { js, drawn: (performance.now() - t0) / 60 };
  });
  console.log(`page ${(pages.unit.bytes / 1e3).toFixed(0)} kB for 100 s (2501 frames, 25 per simulated second); per frame: ${cost.js.toFixed(2)} ms of page script + draw call, ${cost.drawn.toFixed(1)} ms until drawn (1280 x 720, software WebGL)`);
  assert.ok(pages.unit.bytes < 1.5e6, 'the page stays small');

  // Fig. 3: the unit at 30 s, from ahead and to the left
  await page.evaluate(() => {
    playback.setTime(30);
    const [x, y] = playback.bodyPosition('hopper');
    playback.view([x + 17, y + 17, 9], [x - 1, y, 0.8], true);
  });
  mkdirSync(figures, { recursive: true });
  await page.screenshot({ path: join(figures, 'fig3-playback.png') });
  assert.deepEqual(errors, []);
  await page.close();
});

test("the paper's single-axle cart: two wheels on the hopper", async () => {
  const { page, errors } = await open('single');
  const counts = await page.evaluate(() => ({ bodies: playback.count('body'), wheels: playback.count('wheel') }));
  assert.deepEqual(counts, { bodies: 3, wheels: 10 });
  await page.evaluate(() => {
    playback.setTime(15);
    const [x, y] = playback.bodyPosition('hopper');
    playback.view([x + 8, y + 12, 4], [x + 1, y, 1.0], true);
  });
  await page.screenshot({ path: join(figures, 'fig3-single-axle.png') });
  assert.deepEqual(errors, []);
  await page.close();
});
