// Loads .glb files with three.js's GLTFLoader, the way a web client does,
// and prints one JSON object per file with the triangles three.js built:
//   {"file", "sceneTriangles", "meshes": [{"index", "name", "triangles", "vertices", "hasNormals"}],
//    "lod": [{"node", "triangles", "distance"}]   // MSFT_lod bundles only
//   }
// Draco: three's own DRACOLoader runs unchanged, with its Web Worker replaced
// by an in-process one (Node has no Web Workers) and its decoder module taken
// from the npm package draco3d instead of being fetched over HTTP.
// MSFT_lod: three.js has no loader for it, so a small GLTFLoader plugin below
// builds a THREE.LOD from the extension and MSFT_screencoverage.
//
//   node tools/js/check_three.mjs FILE.glb ...

import { readFile } from 'node:fs/promises';
import { resolveObjectURL } from 'node:buffer';
import { createRequire } from 'node:module';
import vm from 'node:vm';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { DRACOLoader } from 'three/examples/jsm/loaders/DRACOLoader.js';

const require = createRequire(import.meta.url);
const draco3d = require('draco3d');
const dracoWasm = await readFile(require.resolve('draco3d/draco_decoder.wasm'));

/// A Web Worker stand-in: runs the worker source (DRACOLoader's own worker
/// function) in a vm context whose DracoDecoderModule is draco3d's.
class InProcessWorker {
  constructor(url) {
    this.onmessage = null;
    this.queue = [];
    const sandbox = {
      console,
      DracoDecoderModule: draco3d.createDecoderModule,
      postMessage: (message) => setImmediate(() => this.onmessage && this.onmessage({ data: message })),
      Int8Array, Uint8Array, Int16Array, Uint16Array, Int32Array, Uint32Array, Float32Array, Float64Array,
    };
    sandbox.self = sandbox;
    this.ready = resolveObjectURL(url).text().then((source) => {
      this.context = vm.createContext(sandbox);
      vm.runInContext(source, this.context);
      this.sandbox = sandbox;
      for (const m of this.queue) this.deliver(m);
      this.queue = null;
    });
  }
  deliver(message) {
    setImmediate(() => this.sandbox.onmessage({ data: message }));
  }
  postMessage(message) {
    if (this.queue) this.queue.push(message);
    else this.deliver(message);
  }
  terminate() {}
}
globalThis.Worker = InProcessWorker;

class NodeDRACOLoader extends DRACOLoader {
  _loadLibrary(url, responseType) {
    if (url.endsWith('.wasm')) {
      return Promise.resolve(dracoWasm.buffer.slice(dracoWasm.byteOffset, dracoWasm.byteOffset + dracoWasm.byteLength));
    }
    // The decoder glue is provided as DracoDecoderModule in the worker context.
    return Promise.resolve('');
  }
}

const FOV_DEGREES = 50;

/// MSFT_lod: node 0 of the bundle holds the finest mesh and lists the coarser
/// nodes; MSFT_screencoverage[k] is the smallest fraction of the viewport
/// height covered by the bounding-box diagonal at which level k is shown.
class MSFTLodPlugin {
  constructor(parser) {
    this.parser = parser;
    this.name = 'MSFT_lod';
  }
  async afterRoot(gltf) {
    const json = this.parser.json;
    const lods = [];
    for (const [index, node] of (json.nodes ?? []).entries()) {
      const ext = node.extensions?.[this.name];
      if (!ext) continue;
      const ids = [index, ...ext.ids];
      const coverage = node.extras?.MSFT_screencoverage ?? [];
      const objects = await Promise.all(ids.map((id) => this.parser.getDependency('node', id)));
      const box = new THREE.Box3().setFromObject(objects[0]);
      const diagonal = box.getSize(new THREE.Vector3()).length();
      const lod = new THREE.LOD();
      objects.forEach((object, k) => {
        // Distance at which the diagonal covers coverage[k] of the view height.
        const c = coverage[k - 1];
        const distance = k === 0 || !c ? 0 : diagonal / (2 * c * Math.tan((FOV_DEGREES * Math.PI) / 360));
        lod.addLevel(object.clone(), distance);
      });
      lods.push({ node: index, ids, lod });
    }
    gltf.userData.lods = lods;
  }
}

function triangles(geometry) {
  return geometry.index ? geometry.index.count / 3 : geometry.attributes.position.count / 3;
}

function sceneTriangles(object) {
  let n = 0;
  object.traverse((o) => {
    if (o.isMesh) n += triangles(o.geometry);
  });
  return n;
}

const dracoLoader = new NodeDRACOLoader();
// One worker: draco3d's Node build keeps module state in shared closures, so
// two decoder instances in one process would interfere (a browser isolates
// each worker; here they would share a heap).
dracoLoader.setWorkerLimit(1);
let failed = false;
for (const file of process.argv.slice(2)) {
  try {
    const bytes = await readFile(file);
    const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
    const loader = new GLTFLoader();
    loader.setDRACOLoader(dracoLoader);
    loader.register((parser) => new MSFTLodPlugin(parser));
    const gltf = await loader.parseAsync(buffer, '');
    const meshes = [];
    for (let i = 0; i < (gltf.parser.json.meshes ?? []).length; ++i) {
      const group = await gltf.parser.getDependency('mesh', i);
      const parts = group.isMesh ? [group] : group.children.filter((c) => c.isMesh);
      meshes.push({
        index: i,
        name: gltf.parser.json.meshes[i].name ?? '',
        triangles: parts.reduce((s, m) => s + triangles(m.geometry), 0),
        vertices: parts.reduce((s, m) => s + m.geometry.attributes.position.count, 0),
        hasNormals: parts.every((m) => !!m.geometry.attributes.normal),
      });
    }
    const out = { file, three: THREE.REVISION, sceneTriangles: sceneTriangles(gltf.scene), meshes };
    if (gltf.userData.lods?.length) {
      out.lod = gltf.userData.lods[0].lod.levels.map((l, k) => ({
        node: gltf.userData.lods[0].ids[k],
        triangles: sceneTriangles(l.object),
        distance: l.distance,
      }));
    }
    console.log(JSON.stringify(out));
  } catch (e) {
    failed = true;
    console.log(JSON.stringify({ file, failure: String(e?.stack ?? e) }));
  }
}
dracoLoader.dispose();
process.exit(failed ? 1 : 0);
