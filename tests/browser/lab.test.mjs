// End-to-end test of `illum lab` in headless Chromium: the page loads the Phong grid, a student
// moves the k_s and n sliders, and the picture changes as the lecture's equation says; a click
// explains a pixel; a bad value shows the server's message. Screenshots go to screenshots/.
//
//   LAB_URL=http://127.0.0.1:PORT/ node --test lab.test.mjs   (a server already running)
//   node --test lab.test.mjs                                    (starts ../../target/release/illum lab)
//
// Environment: LAB_URL; ILLUM (the binary, when the test starts the server); CHROMIUM (default
// /usr/bin/chromium); LAB_README_SCREENSHOT (also save the README's screenshot there);
// LAB_FRAMES (frames timed, default 40).
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

const here = path.dirname(fileURLToPath(import.meta.url));
const shots = path.join(here, "screenshots");
fs.mkdirSync(shots, { recursive: true });

let server = null;
let url = process.env.LAB_URL;
let context, page, profile;
const pageErrors = [];
const requests = [];

async function startServer() {
  const bin = process.env.ILLUM || path.join(process.env.CARGO_TARGET_DIR || path.join(here, "../../target"), "release/illum");
  server = spawn(bin, ["lab", "--port", "0"], { cwd: path.join(here, "../.."), stdio: ["ignore", "pipe", "inherit"] });
  return await new Promise((resolve, reject) => {
    let out = "";
    server.stdout.on("data", (d) => {
      out += d;
      const m = out.match(/http:\/\/\S+/);
      if (m) resolve(m[0]);
    });
    server.on("exit", (code) => reject(new Error(`illum lab exited with ${code}`)));
  });
}

before(async () => {
  if (!url) url = await startServer();
  profile = fs.mkdtempSync(path.join(os.tmpdir(), "illum-lab-chromium-"));
  context = await chromium.launchPersistentContext(profile, {
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    headless: true,
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
      "--disable-component-update", "--disable-sync", "--no-first-run"],
    viewport: { width: 1600, height: 1000 },
  });
  page = context.pages()[0] || await context.newPage();
  page.on("pageerror", (e) => pageErrors.push(e.message));
  // Nothing but the lab server: the page works offline (checked at the end).
  page.on("request", (r) => requests.push(r.url()));
  await page.goto(url);
  await page.waitForFunction(() => window.illumLab && window.illumLab.frames > 0, null, { timeout: 20000 });
  await idle();
});

after(async () => {
  if (context) await context.close();
  if (profile) fs.rmSync(profile, { recursive: true, force: true });
  if (server) server.kill();
});

const idle = () => page.evaluate(() => window.illumLab.idle());

/** Statistics of the canvas: the brightest red pixel in a box, and how many exceed a threshold. */
async function canvasStats(box, threshold) {
  return page.evaluate(([box, threshold]) => {
    const c = document.getElementById("image");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let best = { v: -1, x: 0, y: 0 }, bright = 0;
    for (let y = box.y0; y < box.y1; y++) for (let x = box.x0; x < box.x1; x++) {
      const r = d[4 * (y * c.width + x)];
      if (r > best.v) best = { v: r, x, y };
      if (r > threshold) bright++;
    }
    return { width: c.width, height: c.height, best, bright };
  }, [box, threshold]);
}

async function pixelAt(x, y) {
  return page.evaluate(([x, y]) => {
    const c = document.getElementById("image");
    return Array.from(c.getContext("2d").getImageData(x, y, 1, 1).data.slice(0, 3));
  }, [x, y]);
}

/** Move a range slider with the keyboard: Home, then `steps` presses of the right arrow. */
async function keySlider(id, steps, fromHome = true) {
  const s = page.locator("#" + id);
  await s.focus();
  if (fromHome) await page.keyboard.press("Home");
  for (let i = 0; i < steps; i++) await page.keyboard.press("ArrowRight");
  await idle();
  return Number(await page.locator(`#${id}-value`).inputValue());
}

/** Drag a range slider's thumb with the mouse to the fraction `to` of its track. */
async function dragSlider(id, to) {
  const s = page.locator("#" + id);
  const b = await s.boundingBox();
  const [value, min, max] = await s.evaluate((e) => [Number(e.value), Number(e.min), Number(e.max)]);
  const thumb = 8; // half the thumb's width: the track runs from b.x + thumb to b.x + b.width − thumb
  const xAt = (f) => b.x + thumb + (b.width - 2 * thumb) * f;
  const y = b.y + b.height / 2;
  await page.mouse.move(xAt((value - min) / (max - min)), y);
  await page.mouse.down();
  await page.mouse.move(xAt(to), y, { steps: 12 });
  await page.mouse.up();
  await idle();
  return Number(await page.locator(`#${id}-value`).inputValue());
}

// The Phong grid as the lab shows it at 512 px: 512×288, orthographic, 8 units high, eye on +z;
// the middle sphere (k_a = 0.1, k_d = 0.45, I_a = I_p = 1, light at (−20, 20, 40)) at the origin.
const W = 512, H = 288, HALF_H = 4, HALF_W = 4 * W / H;
const MIDDLE = { x0: 220, x1: 292, y0: 108, y1: 180 };
const LIGHT = [-20, 20, 40];

/** The lecture's equation at pixel (i, j) of the middle sphere, for k_s and n (null: background). */
function model(i, j, ks, n) {
  const sx = (2 * (i + 0.5) / W - 1) * HALF_W, sy = (1 - 2 * (j + 0.5) / H) * HALF_H;
  const r2 = sx * sx + sy * sy;
  if (r2 >= 1) return null;
  const N = [sx, sy, Math.sqrt(1 - r2)]; // P = N on the unit sphere
  let L = LIGHT.map((c, k) => c - N[k]);
  const len = Math.hypot(...L);
  L = L.map((c) => c / len);
  const ndl = N[0] * L[0] + N[1] * L[1] + N[2] * L[2];
  const R = N.map((c, k) => 2 * c * ndl - L[k]);
  const rv = R[2]; // V = (0, 0, 1)
  const S = ndl > 0 ? Math.pow(Math.max(rv, 0), n) : 0;
  return 0.1 + 0.45 * Math.max(ndl, 0) + ks * S;
}
const byte = (i) => Math.round(255 * Math.min(1, Math.max(0, i)));

test("the page opens the lecture's Phong grid", async () => {
  assert.equal(await page.locator("#scene").inputValue(), "figure:phong-grid");
  const st = await canvasStats(MIDDLE, 0);
  assert.deepEqual([st.width, st.height], [W, H]);
  // Before any slider moves, the middle sphere is the figure's: k_s = 0.25, n = 10.
  const [r] = await pixelAt(st.best.x, st.best.y);
  assert.equal(r, byte(model(st.best.x, st.best.y, 0.25, 10)));
  // Every control has an accessible name: a <label for>, or an aria-label.
  const unnamed = await page.locator("input, select, button, canvas").evaluateAll((els) =>
    els.filter((e) => !(e.labels && e.labels.length) && !e.getAttribute("aria-label") && !e.textContent.trim())
      .map((e) => e.id || e.outerHTML.slice(0, 60)));
  assert.deepEqual(unnamed, []);
  // n's slider is logarithmic: its middle is √1000 ≈ 31.6.
  await page.locator("#n").evaluate((e) => { e.value = "500"; e.dispatchEvent(new Event("input")); });
  assert.equal(await page.locator("#n-value").inputValue(), "31.6");
  await page.locator("#n").evaluate((e) => { e.value = "1000"; e.dispatchEvent(new Event("input")); });
  assert.equal(await page.locator("#n-value").inputValue(), "1000");
  await idle();
  await page.screenshot({ path: path.join(shots, "01-start.png") });
});

let highlight;

test("the highlight pixel brightens with k_s as the equation says", async () => {
  // Every sphere gets the same material: set n first (typed), then move the k_s slider.
  await page.locator("#n-value").fill("20");
  await page.locator("#n-value").press("Enter");
  await idle();
  const values = [];
  let ks = await keySlider("ks", 10); // 0.10
  const first = await canvasStats(MIDDLE, 0);
  highlight = { x: first.best.x, y: first.best.y };
  const framesBefore = await page.evaluate(() => window.illumLab.frames);
  for (const [steps, expected] of [[0, 0.1], [20, 0.3], [15, 0.45]]) {
    if (steps) ks = await keySlider("ks", steps, false);
    assert.ok(Math.abs(ks - expected) < 1e-9, `k_s slider at ${ks}, expected ${expected}`);
    const [r] = await pixelAt(highlight.x, highlight.y);
    const predicted = byte(model(highlight.x, highlight.y, ks, 20));
    assert.ok(Math.abs(r - predicted) <= 1, `k_s = ${ks}: pixel ${r}, the equation gives ${predicted}`);
    values.push(r);
  }
  assert.ok(values[0] < values[1] && values[1] < values[2], `the highlight brightens: ${values}`);
  // Stale states were dropped: 35 key presses, far fewer frames is allowed, more is not.
  const frames = (await page.evaluate(() => window.illumLab.frames)) - framesBefore;
  assert.ok(frames <= 35, `${frames} frames for 35 slider moves`);
  await page.screenshot({ path: path.join(shots, "02-ks.png") });
});

test("the highlight shrinks as n grows, by the equation's area", async () => {
  const counts = [];
  const THRESHOLD = 150; // above 255·(k_a + k_d) = 140: only the specular term gets there
  for (const to of [0.3, 0.6, 0.9]) {
    const n = await dragSlider("n", to);
    const st = await canvasStats(MIDDLE, THRESHOLD);
    let predicted = 0;
    for (let j = MIDDLE.y0; j < MIDDLE.y1; j++) for (let i = MIDDLE.x0; i < MIDDLE.x1; i++) {
      const I = model(i, j, 0.45, n);
      if (I !== null && byte(I) > THRESHOLD) predicted++;
    }
    assert.ok(Math.abs(st.bright - predicted) <= 2 + 0.02 * predicted,
      `n = ${n}: ${st.bright} bright pixels, the equation gives ${predicted}`);
    counts.push({ n, bright: st.bright });
  }
  assert.ok(counts[0].n < counts[1].n && counts[1].n < counts[2].n, JSON.stringify(counts));
  assert.ok(counts[0].bright > counts[1].bright && counts[1].bright > counts[2].bright,
    `the highlight shrinks: ${JSON.stringify(counts)}`);
  await page.screenshot({ path: path.join(shots, "03-n.png") });
});

test("clicking a pixel explains it with the current values", async () => {
  const n = Number(await page.locator("#n-value").inputValue());
  const st = await canvasStats(MIDDLE, 0);
  const target = { x: st.best.x, y: st.best.y };
  const box = await page.locator("#image").boundingBox();
  await page.mouse.click(box.x + (target.x + 0.5) * box.width / W, box.y + (target.y + 0.5) * box.height / H);
  await idle();
  const e = await page.evaluate(() => window.illumLab.lastExplanation);
  assert.ok(Math.abs(e.pixel[0] - target.x) <= 1 && Math.abs(e.pixel[1] - target.y) <= 1,
    `clicked (${target.x}, ${target.y}), explained ${e.pixel}`);
  target.x = e.pixel[0]; target.y = e.pixel[1];
  const text = async (term) => (await page.locator(`#explain-body [data-term="${term}"]`).first().textContent()).trim();
  assert.equal(await text("k_s"), "0.45");
  assert.equal(await text("n"), String(Number(n.toPrecision(4))));
  assert.equal(await text("k_d"), "0.45");
  assert.equal(await text("bytes"), (await pixelAt(target.x, target.y)).join(", "));
  const t = e.samples[0].terms, l = t.lights[0];
  assert.equal(e.samples[0].hit.material, "ks1_n2");
  assert.ok(Math.abs(l.specular[0] - 0.45 * l.spec) < 1e-5, "specular = k_s · S");
  assert.ok(Math.abs(l.diffuse[0] - 0.45 * l.n_dot_l) < 1e-5, "diffuse = k_d · N·L");
  assert.ok(Math.abs(t.local[0] - (0.1 + 0.45 * l.n_dot_l + 0.45 * l.spec)) < 1e-5);
  assert.ok(Math.abs(l.spec - Math.pow(l.cos_spec, n)) < 1e-4, "S = (R·V)^n");
  // The shown equation carries the same numbers.
  const eq = await page.locator("#equation-values").textContent();
  assert.ok(eq.includes(`0.45·1·max(R·V, 0)^${Number(n.toPrecision(4))}`), eq);
  await page.screenshot({ path: path.join(shots, "04-explain.png") });
  if (process.env.LAB_README_SCREENSHOT) {
    // The README's picture: the highlights at n = 27, the clicked pixel explained.
    await page.locator("#n-value").fill("27");
    await page.locator("#n-value").press("Enter");
    await idle();
    await page.screenshot({ path: process.env.LAB_README_SCREENSHOT, clip: { x: 0, y: 0, width: 1600, height: 1000 } });
  }
  // The breakdown follows the sliders: one more k_s step and the pixel is explained again.
  await keySlider("ks", 1, false);
  const again = await page.evaluate(() => window.illumLab.lastExplanation);
  assert.equal(again.samples[0].terms.k_s[0], 0.46);
});

test("a bad value shows the server's message, and a good one clears it", async () => {
  await page.locator("#att-form").selectOption("clamped");
  await idle();
  await page.locator("#att-kc-value").fill("-1");
  await page.locator("#att-kc-value").press("Enter");
  await idle();
  const msg = await page.locator("#error").textContent();
  assert.equal(msg, "`light[0].attenuation.kc` is -1: expected a finite number ≥ 0");
  await page.locator("#att-kc-value").fill("1");
  await page.locator("#att-kc-value").press("Enter");
  await idle();
  assert.equal(await page.locator("#error").textContent(), "");
  await page.screenshot({ path: path.join(shots, "05-error-cleared.png") });
});

test("another scene loads from the picker", async () => {
  await page.locator("#scene").selectOption("figure:depth-cue");
  await page.waitForFunction(() => window.illumLab.state.id === "figure:depth-cue");
  await idle();
  assert.equal(await page.locator("#cue-on").isChecked(), true);
  assert.equal(await page.locator("#error").textContent(), "");
  await page.screenshot({ path: path.join(shots, "06-depth-cue.png") });
  await page.locator("#scene").selectOption("figure:phong-grid");
  await page.waitForFunction(() => window.illumLab.state.id === "figure:phong-grid");
  await idle();
});

test("a textured scene gets the Textures menu: on, off and one map alone change the picture", async () => {
  const checksum = () => page.evaluate(() => {
    const c = document.getElementById("image");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let s = 0;
    for (let i = 0; i < d.length; i += 4) s = (s * 31 + d[i] * 3 + d[i + 1] * 5 + d[i + 2] * 7) % 1000000007;
    return s;
  });
  assert.equal(await page.locator("#textures-row").isVisible(), false, "the Phong grid has no maps");
  await page.locator("#scene").selectOption("scenes/textures-bump-normal.toml");
  await page.waitForFunction(() => window.illumLab.state.id === "scenes/textures-bump-normal.toml");
  await idle();
  assert.equal(await page.locator("#textures-row").isVisible(), true);
  const options = await page.locator("#textures option").evaluateAll((os) => os.map((o) => o.value));
  assert.deepEqual(options, ["on", "off", "bump", "norm"]);
  const on = await checksum();
  await page.locator("#textures").selectOption("off");
  await idle();
  const off = await checksum();
  await page.locator("#textures").selectOption("norm");
  await idle();
  const norm = await checksum();
  assert.notEqual(on, off);
  assert.notEqual(norm, off);
  assert.notEqual(norm, on);
  assert.equal(await page.locator("#error").textContent(), "");
  await page.screenshot({ path: path.join(shots, "07-textures-norm-alone.png") });
  await page.locator("#scene").selectOption("figure:phong-grid");
  await page.waitForFunction(() => window.illumLab.state.id === "figure:phong-grid");
  await idle();
});

test("an uploaded image is graded: the picture itself matches, upside down it does not", async () => {
  // The canvas's own pixels as a PNG, and the same flipped: a student's two submissions.
  const pngOf = (flip) => page.evaluate(async (flip) => {
    const c = document.getElementById("image");
    const t = document.createElement("canvas");
    t.width = c.width; t.height = c.height;
    const g = t.getContext("2d");
    if (flip) { g.translate(0, c.height); g.scale(1, -1); }
    g.drawImage(c, 0, 0);
    const blob = await new Promise((r) => t.toBlob(r, "image/png"));
    return Array.from(new Uint8Array(await blob.arrayBuffer()));
  }, flip);
  const upload = async (bytes) => {
    await page.locator("#compare-file").setInputFiles({ name: "student.png", mimeType: "image/png",
      buffer: Buffer.from(bytes) });
    await page.waitForFunction(() => document.body.dataset.graded);
    assert.equal(await page.evaluate(() => document.body.dataset.graded), "ok");
    return page.locator("#compare-report").textContent();
  };
  assert.match(await upload(await pngOf(false)), /^matches/);
  const report = await upload(await pngOf(true));
  assert.match(report, /^does not match/);
  assert.match(report, /1\. image-flipped-y/);
  await page.locator("#compare").screenshot({ path: path.join(shots, "08-compare.png") });
});

test("latency: a 512×512 frame of the Phong grid, request to pixels in the canvas", async () => {
  const count = Number(process.env.LAB_FRAMES || 40);
  const size = { width: 512, height: 512 };
  const run = (format, n) => page.evaluate(([n, size, format]) => window.illumLab.timeFrames(n, size, format), [n, size, format]);
  await run("rgba", 3); // warm up: the first frame also finds what each pixel sees
  const rgba = await run("rgba", count);
  await run("png", 2);
  const png = await run("png", Math.ceil(count / 2));
  const median = (xs) => { const s = [...xs].sort((a, b) => a - b); return s[Math.floor(s.length / 2)]; };
  const p90 = (xs) => { const s = [...xs].sort((a, b) => a - b); return s[Math.floor(s.length * 0.9)]; };
  const summary = (frames) => ({
    frames: frames.length,
    end_to_end_ms: { median: median(frames.map((f) => f.ms)), p90: p90(frames.map((f) => f.ms)), min: Math.min(...frames.map((f) => f.ms)) },
    server_total_ms: { median: median(frames.map((f) => f.server.total)), min: Math.min(...frames.map((f) => f.server.total)) },
    server_shade_ms: median(frames.map((f) => f.server.shade)),
    server_encode_ms: median(frames.map((f) => f.server.encode)),
  });
  const report = { rgba: summary(rgba), png: summary(png), loadavg: os.loadavg(), cpus: os.cpus().length };
  fs.writeFileSync(path.join(shots, "latency.json"), JSON.stringify(report, null, 2) + "\n");
  const line = (k) => `${k}: end to end median ${report[k].end_to_end_ms.median.toFixed(1)} ms ` +
    `(p90 ${report[k].end_to_end_ms.p90.toFixed(1)}, min ${report[k].end_to_end_ms.min.toFixed(1)}), ` +
    `server median ${report[k].server_total_ms.median.toFixed(1)} ms (shade ${report[k].server_shade_ms.toFixed(1)}, encode ${report[k].server_encode_ms.toFixed(1)})`;
  console.log(`lab latency, 512×512 Phong grid, load average ${os.loadavg()[0].toFixed(2)}:\n  ${line("rgba")}\n  ${line("png")}`);
  // A sanity bound only: the budget (30 ms) is measured and recorded in BENCHMARKS.md, on a
  // quiet machine; CI shares its two cores with the build.
  assert.ok(report.rgba.end_to_end_ms.median < 500, JSON.stringify(report));
  assert.deepEqual(pageErrors, []);
  const outside = requests.filter((u) => !u.startsWith(url) && !u.startsWith("data:"));
  assert.deepEqual(outside, [], "the page asked for something beyond the lab server");
});
