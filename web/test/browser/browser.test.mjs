// The browser tests (issue 10, parts 3 and 4): one headless Chromium and one static server for all
// suites (records.mjs, fracture.mjs, demo.mjs). Run by scripts/test_web.sh; alone:
// `node --test web/test/browser/`. They skip, saying why, without the CLI build, Chromium,
// web/dist/meshbits.wasm or web/node_modules.
import { after } from 'node:test';

import { closeShared } from './helpers.mjs';
import './records.mjs';
import './fracture.mjs';
import './demo.mjs';

after(closeShared, { timeout: 60000 });
