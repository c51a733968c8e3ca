// Opens a ripples report folder (`--report DIR`) in headless Chromium and
// checks what a reader would see: the page loads with no console error, no
// page error and no failed request; every image loads; the rows and their
// verdicts on the page equal those of the run's JSON file; a screenshot at
// 1280 px is not blank.
//
//   node ci/report-check.mjs DIR JSON [SCREENSHOT.png]
//
// Needs playwright-core (ci/report-check installs it) and /usr/bin/chromium.
import { chromium } from "playwright-core";
import { readFileSync, writeFileSync } from "node:fs";
import { inflateSync } from "node:zlib";
import { resolve } from "node:path";
import { pathToFileURL } from "node:url";

const [dir, jsonFile, shot] = process.argv.slice(2);
if (!dir || !jsonFile) {
  console.error("usage: node ci/report-check.mjs DIR JSON [SCREENSHOT.png]");
  process.exit(2);
}

// The (key, verdict) pairs a report of this JSON document must show.
function expectedRows(doc) {
  switch (doc.kind) {
    case "ripples-conform":
      return [
        ...doc.cases.map((c) => [c.case, c.verdict]),
        ...doc.not_run.map((n) => [n, "skipped"]),
      ];
    case "ripples-verify":
      return doc.rows.map((r) => [r.key, r.verdict]);
    default:
      // compare (orders, over time, models) and bench carry the rows of
      // their page as report_rows.
      if (Array.isArray(doc.report_rows)) return doc.report_rows.map((r) => [r.key, r.verdict]);
      throw new Error(`no rule for JSON kind ${doc.kind}`);
  }
}

// Share of the pixels of a PNG (8-bit RGB or RGBA) that differ from its
// first pixel.
function inkShare(png) {
  let pos = 8, width = 0, height = 0, channels = 0;
  const idat = [];
  while (pos < png.length) {
    const len = png.readUInt32BE(pos);
    const type = png.toString("ascii", pos + 4, pos + 8);
    const data = png.subarray(pos + 8, pos + 8 + len);
    if (type === "IHDR") {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      if (data[8] !== 8 || (data[9] !== 2 && data[9] !== 6)) throw new Error("not an 8-bit RGB(A) PNG");
      channels = data[9] === 6 ? 4 : 3;
    } else if (type === "IDAT") idat.push(data);
    pos += 12 + len;
  }
  const raw = inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const out = Buffer.alloc(height * stride);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)];
    for (let x = 0; x < stride; x++) {
      const v = raw[y * (stride + 1) + 1 + x];
      const a = x >= channels ? out[y * stride + x - channels] : 0;
      const b = y > 0 ? out[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? out[(y - 1) * stride + x - channels] : 0;
      let p;
      if (f === 0) p = 0;
      else if (f === 1) p = a;
      else if (f === 2) p = b;
      else if (f === 3) p = (a + b) >> 1;
      else {
        const q = a + b - c, pa = Math.abs(q - a), pb = Math.abs(q - b), pc = Math.abs(q - c);
        p = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      out[y * stride + x] = (v + p) & 255;
    }
  }
  let ink = 0;
  for (let i = 0; i < width * height; i++) {
    for (let k = 0; k < 3; k++) {
      if (out[i * channels + k] !== out[k]) { ink++; break; }
    }
  }
  return ink / (width * height);
}

const problems = [];
const browser = await chromium.launch({
  executablePath: "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  page.on("console", (m) => { if (m.type() === "error") problems.push(`console error: ${m.text()}`); });
  page.on("pageerror", (e) => problems.push(`page error: ${e.message}`));
  page.on("requestfailed", (r) => problems.push(`request failed: ${r.url()} (${r.failure()?.errorText})`));
  page.on("request", (r) => { if (!r.url().startsWith("file:")) problems.push(`a request leaves the folder: ${r.url()}`); });
  await page.goto(pathToFileURL(resolve(dir, "index.html")).href, { waitUntil: "load" });
  const images = await page.$$eval("img", (imgs) => imgs.map((i) => [i.getAttribute("src"), i.complete && i.naturalWidth > 0]));
  for (const [src, ok] of images) if (!ok) problems.push(`image did not load: ${src}`);
  const rows = await page.$$eval("tr[data-key]", (trs) => trs.map((t) => [t.dataset.key, t.dataset.verdict]));
  const want = expectedRows(JSON.parse(readFileSync(jsonFile, "utf8")));
  const show = (r) => r.map(([k, v]) => `${k}=${v}`).join(", ");
  if (JSON.stringify(rows) !== JSON.stringify(want)) {
    problems.push(`rows on the page differ from the JSON:\n  page: ${show(rows)}\n  JSON: ${show(want)}`);
  }
  const png = await page.screenshot({ fullPage: true });
  if (shot) writeFileSync(shot, png);
  const share = inkShare(png);
  if (share < 0.02) problems.push(`the screenshot is nearly blank (${(share * 100).toFixed(2)} % of pixels differ from the background)`);
  console.log(`${dir}: ${rows.length} rows as in the JSON, ${images.length} images loaded, screenshot ${(share * 100).toFixed(1)} % ink`);
} finally {
  await browser.close();
}
if (problems.length) {
  for (const p of problems) console.error(`report-check: ${p}`);
  process.exit(1);
}
