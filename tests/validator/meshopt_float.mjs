// Writes IN as OUT with EXT_meshopt_compression and float positions kept (the meshopt codec
// without quantization or filters: lossless on the bytes). `gltf-transform meshopt` always
// quantizes POSITION (KHR_mesh_quantization), whatever its --level; this is what gltfpack -noq -c
// produces. Usage: node meshopt_float.mjs IN OUT (beside validate.mjs, which shares its node_modules).
import { NodeIO } from '@gltf-transform/core';
import { ALL_EXTENSIONS, EXTMeshoptCompression } from '@gltf-transform/extensions';
import { MeshoptDecoder, MeshoptEncoder } from 'meshoptimizer';

const [input, output] = process.argv.slice(2);
await MeshoptEncoder.ready;
await MeshoptDecoder.ready;
const io = new NodeIO()
  .registerExtensions(ALL_EXTENSIONS)
  .registerDependencies({ 'meshopt.encoder': MeshoptEncoder, 'meshopt.decoder': MeshoptDecoder });
const doc = await io.read(input);
doc
  .createExtension(EXTMeshoptCompression)
  .setRequired(true)
  .setEncoderOptions({ method: EXTMeshoptCompression.EncoderMethod.QUANTIZE });
await io.write(output, doc);
