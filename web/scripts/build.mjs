// Builds the viewer into web/dist: index.html, style.css, main.js (viewer + three.js) and
// emulator.js (the IWER WebXR emulator, loaded only with ?emulate=1).
//   node scripts/build.mjs              build
//   node scripts/build.mjs --if-needed  build only when a source is newer than dist/
import { build } from 'esbuild';
import { copyFile, mkdir, readdir, rm, stat, writeFile } from 'node:fs/promises';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const webDir = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const srcDir = path.join(webDir, 'src');
const distDir = path.join(webDir, 'dist');
const stampFile = path.join(distDir, '.build-stamp');
const STATIC_FILES = ['index.html', 'style.css'];

async function newestInput() {
  let newest = 0;
  const visit = async (dir) => {
    for (const entry of await readdir(dir, { withFileTypes: true })) {
      const full = path.join(dir, entry.name);
      if (entry.isDirectory()) await visit(full);
      else newest = Math.max(newest, (await stat(full)).mtimeMs);
    }
  };
  await visit(srcDir);
  for (const file of ['package-lock.json', 'scripts/build.mjs']) {
    newest = Math.max(newest, (await stat(path.join(webDir, file))).mtimeMs);
  }
  return newest;
}

async function upToDate() {
  try {
    return (await stat(stampFile)).mtimeMs >= (await newestInput());
  } catch {
    return false;
  }
}

async function main() {
  if (process.argv.includes('--if-needed') && (await upToDate())) {
    console.log('viewer: dist/ is up to date');
    return;
  }
  const started = Date.now();
  await rm(distDir, { recursive: true, force: true });
  await mkdir(distDir, { recursive: true });
  const result = await build({
    absWorkingDir: webDir,
    entryPoints: { main: 'src/main.js', emulator: 'src/emulator.js' },
    outdir: 'dist',
    bundle: true,
    format: 'esm',
    platform: 'browser',
    target: ['es2022', 'chrome110', 'firefox115', 'safari16'],
    minify: true,
    sourcemap: true,
    legalComments: 'linked',
    logLevel: 'warning',
    metafile: true,
  });
  for (const file of STATIC_FILES) await copyFile(path.join(srcDir, file), path.join(distDir, file));
  await writeFile(stampFile, `${new Date().toISOString()}\n`);
  const sizes = Object.entries(result.metafile.outputs)
    .filter(([name]) => name.endsWith('.js'))
    .map(([name, out]) => `${path.basename(name)} ${(out.bytes / 1024).toFixed(0)} KiB`);
  console.log(`viewer: built dist/ in ${Date.now() - started} ms (${sizes.join(', ')})`);
}

main().catch((error) => {
  console.error(`viewer build failed: ${error.message}`);
  process.exit(1);
});
