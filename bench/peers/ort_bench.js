#!/usr/bin/env node
// ONNX Runtime peer: runs one ONNX model on .npy inputs with onnxruntime-node (CPU execution
// provider), intra-op threads = N, inter-op 1, sequential execution, all graph optimizations.
// Prints the latency and memory, and a last line "RESULT {json}" for compare.sh.
'use strict';
const fs = require('fs');
const path = require('path');

const USAGE = `usage: node ort_bench.js MODEL.onnx [options]
  --input NAME=FILE.npy   graph input NAME (repeatable; float32, uint8, int64, int32, bool)
  --threads N             intra-op threads (default 1); inter-op threads are 1
  --runs R                timed runs (default 10) after --warmup runs (default 1)
  --warmup W
  --output-dir DIR        write every output as DIR/NAME.npy (float32 outputs only)
  --ort-dir DIR           folder holding node_modules/onnxruntime-node (default: next to
                          this script's build/peers, or $ORT_DIR)
`;

function fail(msg) { process.stderr.write(`ort_bench: ${msg}\n`); process.exit(2); }

function parseArgs(argv) {
  const o = { inputs: [], threads: 1, runs: 10, warmup: 1, outputDir: '', ortDir: process.env.ORT_DIR || '' };
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    const next = () => { if (i + 1 >= argv.length) fail(`${a} needs a value`); return argv[++i]; };
    const int = (v) => { const n = Number(v); if (!Number.isInteger(n) || n < 0) fail(`${a}: not an integer: ${v}`); return n; };
    if (a === '-h' || a === '--help') { process.stdout.write(USAGE); process.exit(0); }
    else if (a === '--input') { const v = next(); const eq = v.indexOf('='); if (eq <= 0) fail(`--input NAME=FILE, got ${v}`); o.inputs.push([v.slice(0, eq), v.slice(eq + 1)]); }
    else if (a === '--threads') o.threads = int(next());
    else if (a === '--runs') o.runs = Math.max(1, int(next()));
    else if (a === '--warmup') o.warmup = int(next());
    else if (a === '--output-dir') o.outputDir = next();
    else if (a === '--ort-dir') o.ortDir = next();
    else if (a.startsWith('-')) fail(`unknown option ${a}`);
    else if (!o.model) o.model = a;
    else fail(`more than one model: ${o.model}, ${a}`);
  }
  if (!o.model) fail('no model given');
  return o;
}

const NPY_TYPES = {
  '<f4': ['float32', Float32Array], '|u1': ['uint8', Uint8Array], '<i8': ['int64', BigInt64Array],
  '<i4': ['int32', Int32Array], '|b1': ['bool', Uint8Array],
};

function readNpy(file) {
  const buf = fs.readFileSync(file);
  if (buf.length < 10 || buf.toString('latin1', 0, 6) !== '\x93NUMPY') fail(`${file}: not an .npy file`);
  const major = buf[6];
  const hlen = major === 1 ? buf.readUInt16LE(8) : buf.readUInt32LE(8);
  const start = major === 1 ? 10 + hlen : 12 + hlen;
  const header = buf.toString('latin1', major === 1 ? 10 : 12, start);
  const descr = /'descr':\s*'([^']+)'/.exec(header);
  const order = /'fortran_order':\s*(True|False)/.exec(header);
  const shape = /'shape':\s*\(([^)]*)\)/.exec(header);
  if (!descr || !order || !shape || order[1] !== 'False' || !NPY_TYPES[descr[1]]) fail(`${file}: unsupported .npy header ${header}`);
  const dims = shape[1].split(',').map((s) => s.trim()).filter((s) => s.length).map(Number);
  const [type, Arr] = NPY_TYPES[descr[1]];
  const count = dims.reduce((a, b) => a * b, 1);
  const bytes = buf.subarray(start, start + count * Arr.BYTES_PER_ELEMENT);
  if (bytes.length !== count * Arr.BYTES_PER_ELEMENT) fail(`${file}: truncated`);
  const data = new Arr(count);
  new Uint8Array(data.buffer).set(bytes);  // copy: the file buffer may be unaligned
  return { type: type === 'bool' ? 'bool' : type, data: type === 'bool' ? Array.from(data, Boolean) : data, dims };
}

function writeNpyFloat32(file, dims, data) {
  let header = `{'descr': '<f4', 'fortran_order': False, 'shape': (${dims.join(', ')}${dims.length === 1 ? ',' : ''}), }`;
  const pad = 64 - ((10 + header.length + 1) % 64);
  header += ' '.repeat(pad % 64) + '\n';
  const head = Buffer.alloc(10);
  head.write('\x93NUMPY', 0, 'latin1'); head[6] = 1; head[7] = 0; head.writeUInt16LE(header.length, 8);
  fs.writeFileSync(file, Buffer.concat([head, Buffer.from(header, 'latin1'), Buffer.from(data.buffer, data.byteOffset, data.byteLength)]));
}

function loadOrt(dir) {
  const candidates = [dir, path.resolve(__dirname, '../../build/peers')].filter(Boolean);
  for (const d of candidates) {
    const p = path.join(d, 'node_modules', 'onnxruntime-node');
    if (fs.existsSync(p)) return require(p);
  }
  fail(`onnxruntime-node not found under ${candidates.join(' or ')} (run bench/peers/compare.sh, which installs it)`);
}

function median(xs) { const s = [...xs].sort((a, b) => a - b); return s[Math.floor((s.length - 1) / 2)]; }

async function main() {
  const o = parseArgs(process.argv.slice(2));
  const ort = loadOrt(o.ortDir);
  const feeds = {};
  for (const [name, file] of o.inputs) { const a = readNpy(file); feeds[name] = new ort.Tensor(a.type, a.data, a.dims); }
  const rssBefore = process.resourceUsage().maxRSS * 1024;  // kB -> bytes; module and inputs loaded
  const t0 = process.hrtime.bigint();
  const session = await ort.InferenceSession.create(o.model, {
    executionProviders: ['cpu'], intraOpNumThreads: o.threads, interOpNumThreads: 1,
    executionMode: 'sequential', graphOptimizationLevel: 'all',
  });
  const loadMs = Number(process.hrtime.bigint() - t0) / 1e6;
  const missing = session.inputNames.filter((n) => !(n in feeds));
  if (missing.length) fail(`no --input for ${missing.join(', ')}`);
  let out;
  for (let i = 0; i < o.warmup; ++i) out = await session.run(feeds);
  const times = [];
  for (let i = 0; i < o.runs; ++i) {
    const t = process.hrtime.bigint();
    out = await session.run(feeds);
    times.push(Number(process.hrtime.bigint() - t) / 1e6);
  }
  const peak = process.resourceUsage().maxRSS * 1024;
  if (o.outputDir) {
    fs.mkdirSync(o.outputDir, { recursive: true });
    for (const name of session.outputNames) {
      if (out[name].type === 'float32') writeNpyFloat32(path.join(o.outputDir, `${name}.npy`), out[name].dims, out[name].data);
    }
  }
  const result = {
    peer: 'onnxruntime', version: ort.env.versions ? ort.env.versions.common : '', threads: o.threads,
    runs: o.runs, median_ms: median(times), min_ms: Math.min(...times), load_ms: loadMs,
    peak_rss_bytes: peak, rss_increase_bytes: peak - rssBefore,
  };
  console.log(`onnxruntime ${result.version}: ${o.model} (${o.threads} thread${o.threads === 1 ? '' : 's'})`);
  console.log(`latency over ${o.runs} runs: median ${result.median_ms.toFixed(3)} ms, min ${result.min_ms.toFixed(3)} ms`);
  console.log(`peak RSS ${peak} bytes, +${result.rss_increase_bytes} bytes over the process before the session`);
  console.log('RESULT ' + JSON.stringify(result));
}

main().catch((e) => { process.stderr.write(`ort_bench: ${e && e.stack ? e.stack : e}\n`); process.exit(1); });
