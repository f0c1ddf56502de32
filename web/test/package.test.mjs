// The npm package: `npm pack` (dry run) ships the JS API, the module and its glue, and the
// package's exports resolve to files that exist. The real install is in docs/web.md "Package".
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { existsSync, readFileSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';

import { CHILD_TIMEOUT_MS, ROOT } from './helpers.mjs';

const web = join(ROOT, 'web');

test('npm pack ships meshbits.mjs and dist/meshbits.{mjs,wasm}; exports resolve', () => {
  const r = spawnSync('npm', ['pack', '--dry-run', '--json', '--loglevel=error'], { cwd: web, encoding: 'utf8', timeout: CHILD_TIMEOUT_MS, killSignal: 'SIGKILL' });
  assert.ifError(r.error);
  assert.equal(r.status, 0, r.stderr);
  const [pack] = JSON.parse(r.stdout);
  const files = pack.files.map((f) => f.path);
  for (const f of ['meshbits.mjs', 'dist/meshbits.mjs', 'dist/meshbits.wasm', 'package.json', 'README.md']) {
    assert.ok(files.includes(f), `${f} in ${files.join(', ')}`);
  }
  assert.ok(!files.some((f) => f.startsWith('test/') || f.startsWith('src/') || f.startsWith('node_modules/')), files.join(', '));
  const pkg = JSON.parse(readFileSync(join(web, 'package.json'), 'utf8'));
  assert.equal(pkg.name, 'meshbits');
  assert.equal(pkg.type, 'module');
  for (const target of Object.values(pkg.exports)) {
    assert.ok(existsSync(join(web, target)), `export ${target}`);
    assert.ok(files.includes(target.replace(/^\.\//, '')), `export ${target} is packed`);
  }
});
