// The browser client's interaction constants (the web root's generated js/interaction.js) are
// proto/interaction.json's, every one, exactly, as slabcast-view's are (tests/e2e/
// InteractionConstantsTest.cpp). Usage: node interaction-constants.mjs WEB_ROOT JSON
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
import { join } from 'node:path';

const [webRoot, jsonPath] = process.argv.slice(2);
const constants = JSON.parse(readFileSync(jsonPath, 'utf8')).constants;
const module = await import(pathToFileURL(join(webRoot, 'js', 'interaction.js')).href);
const failures = [];
for (const [name, { value }] of Object.entries(constants)) {
  const exported = module[name.toUpperCase()];
  if (exported !== value) failures.push(`${name}: the module has ${exported}, the JSON ${value}`);
}
const extra = Object.keys(module).filter((k) => !(k.toLowerCase() in constants));
if (extra.length) failures.push(`not in the JSON: ${extra.join(', ')}`);
if (failures.length) {
  console.error(failures.join('\n'));
  process.exit(1);
}
console.log(`${Object.keys(constants).length} interaction constants agree`);
