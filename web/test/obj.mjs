// A minimal Wavefront OBJ reader for the Node tests, the JS twin of tests/testing/simple_obj.hpp:
// `v x y z [r g b]` and `f a b c ...` (indices `i`, `i/t`, `i//n`, `i/t/n`, negative = relative;
// polygons fanned). The meshbits CLI writes every float in its shortest round-trip spelling, so
// Math.fround(Number(text)) is that float exactly (a decimal of at most 9 significant digits that
// reads back to a float is never a double-rounding case).
import { readFileSync } from 'node:fs';

export function readObj(path) {
  const text = readFileSync(path, 'utf8');
  const positions = [];
  const colors = [];
  const indices = [];
  for (const raw of text.split('\n')) {
    const line = raw.trim();
    if (line.startsWith('v ') || line.startsWith('v\t')) {
      const f = line.slice(2).trim().split(/\s+/).map(Number);
      positions.push(f[0], f[1], f[2]);
      if (f.length >= 6) colors.push(f[3], f[4], f[5]);
    } else if (line.startsWith('f ') || line.startsWith('f\t')) {
      const vertexCount = positions.length / 3;
      const face = line.slice(2).trim().split(/\s+/).map((t) => {
        const i = parseInt(t.split('/')[0], 10);
        return i < 0 ? vertexCount + i : i - 1;
      });
      for (let k = 1; k + 1 < face.length; ++k) indices.push(face[0], face[k], face[k + 1]);
    }
  }
  return {
    positions: Float32Array.from(positions),
    colors: colors.length ? Float32Array.from(colors) : null,
    indices: Uint32Array.from(indices),
  };
}
