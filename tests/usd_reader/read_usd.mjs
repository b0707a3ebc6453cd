// Loads a .usda or .usdz with three.js's USDLoader (not semesh code) and prints what it
// found as JSON: every mesh with its name, its parents' names, and its point and face counts.
import { readFileSync } from 'node:fs';
import { USDLoader } from 'three/examples/jsm/loaders/USDLoader.js';

const file = process.argv[2];
const bytes = readFileSync(file);
const loader = new USDLoader();
const input = file.endsWith('.usdz') ? bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength) : bytes.toString('utf8');
const group = loader.parse(input);
const meshes = [];
group.traverse((o) => {
  if (!o.isMesh) return;
  const g = o.geometry;
  const positions = g.attributes.position.count;
  const faces = g.index ? g.index.count / 3 : positions / 3;
  meshes.push({
    name: o.name,
    parent: o.parent ? o.parent.name : '',
    grandparent: o.parent && o.parent.parent ? o.parent.parent.name : '',
    positions,
    faces,
    has_colors: !!g.attributes.color,
    has_normals: !!g.attributes.normal,
  });
});
console.log(JSON.stringify({ meshes }));
