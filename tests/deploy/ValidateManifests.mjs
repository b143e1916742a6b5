// Builds each kustomize overlay of deploy/k8s with `kubectl kustomize` and validates every object
// it gives against the real schemas: the Kubernetes API's (npm kubernetes-models, generated from the
// API's OpenAPI definition) and the Prometheus Operator's CRDs (@kubernetes-models/prometheus-operator).
// Their validators check types, required fields and formats but let unknown fields through, so every
// object is also typed against the same packages' TypeScript interfaces and compiled with tsc, whose
// excess-property check refuses a field the schema does not have (a misspelt readinesProbe). An
// object of a kind neither knows is a failure, not a pass. Then it checks what the deployment
// promises: probes on /healthz and /readyz, nvidia.com/gpu in the GPU overlay, the Ingress hashing
// by volume with websocket timeouts, scraping, the token from a Secret, the catalogue from a volume,
// the configuration from a ConfigMap, a PodDisruptionBudget and an autoscaling/v2 HPA on a Pods metric.
//
// Usage: node ValidateManifests.mjs REPO_ROOT. Installs its packages with `npm ci` when missing;
// exits 77 (skipped) without kubectl or when npm ci cannot run (no registry), 1 on any failure.

import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { spawnSync } from 'node:child_process';
import { tmpdir } from 'node:os';
import { dirname, join, relative } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const root = process.argv[2] || join(here, '..', '..');
const k8s = join(root, 'deploy', 'k8s');

function skip(why) {
  console.log(`SKIP: ${why}`);
  process.exit(77);
}

try {
  execFileSync('kubectl', ['version', '--client'], { stdio: 'ignore', timeout: 30000 });
} catch {
  skip('kubectl is not installed');
}
if (!existsSync(join(here, 'node_modules', 'kubernetes-models')) || !existsSync(join(here, 'node_modules', 'typescript'))) {
  try {
    execFileSync('npm', ['ci', '--no-audit', '--no-fund'], { cwd: here, stdio: 'inherit', timeout: 180000 });
  } catch (e) {
    skip(`npm ci in ${here} failed (${e.message}): the schema packages are not installed`);
  }
}
const { parseAllDocuments } = await import('yaml');

let failures = 0;
let checks = 0;
function check(ok, what) {
  checks++;
  if (!ok) failures++;
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
}

// apiVersion -> the module that holds its kinds.
function modelModule(apiVersion) {
  if (apiVersion.startsWith('monitoring.coreos.com/')) return `@kubernetes-models/prometheus-operator/${apiVersion}`;
  return `kubernetes-models/${apiVersion}`;
}

const typed = []; // [where, object] for the TypeScript check

async function validateObject(obj, where) {
  typed.push([where, obj]);
  const name = `${where}: ${obj.kind} ${obj.metadata?.name}`;
  let Model;
  try {
    Model = (await import(modelModule(obj.apiVersion)))[obj.kind];
  } catch {
    Model = undefined;
  }
  if (!Model) {
    check(false, `${name}: no schema for ${obj.apiVersion} ${obj.kind}`);
    return;
  }
  try {
    new Model(obj).validate();
    check(true, `${name} (${obj.apiVersion}) passes its schema`);
  } catch (e) {
    check(false, `${name} (${obj.apiVersion}): ${e.message}`);
  }
}

function kustomize(dir) {
  const text = execFileSync('kubectl', ['kustomize', dir], { encoding: 'utf8', timeout: 60000 });
  const docs = parseAllDocuments(text);
  for (const d of docs) if (d.errors.length) throw new Error(`${dir}: ${d.errors[0].message}`);
  return docs.map((d) => d.toJS()).filter(Boolean);
}

const byKind = (objects, kind) => objects.filter((o) => o.kind === kind);

function checkOverlay(label, objects, { gpu }) {
  const [deployment] = byKind(objects, 'Deployment');
  check(!!deployment, `${label}: one Deployment`);
  if (!deployment) return;
  const pod = deployment.spec.template;
  const container = pod.spec.containers.find((c) => c.name === 'slabcast-server');
  check(!!container, `${label}: container slabcast-server`);
  if (!container) return;
  check(container.livenessProbe?.httpGet?.path === '/healthz', `${label}: liveness probe on /healthz`);
  check(container.readinessProbe?.httpGet?.path === '/readyz', `${label}: readiness probe on /readyz`);
  check(container.startupProbe?.httpGet?.path === '/healthz', `${label}: startup probe on /healthz (loading time)`);
  const gpus = container.resources?.limits?.['nvidia.com/gpu'];
  check(gpu ? Number(gpus) >= 1 : gpus === undefined, `${label}: nvidia.com/gpu ${gpu ? 'requested' : 'not requested'} (${gpus})`);
  check(container.args?.[0] === '--config' && container.args?.[1] === '/etc/slabcast/slabcast.conf',
    `${label}: the server reads --config /etc/slabcast/slabcast.conf`);
  const volumes = Object.fromEntries(pod.spec.volumes.map((v) => [v.name, v]));
  const mounts = Object.fromEntries(container.volumeMounts.map((m) => [m.name, m]));
  const configMaps = byKind(objects, 'ConfigMap');
  const configMap = configMaps.find((c) => c.metadata.name === volumes.config?.configMap?.name);
  check(!!configMap && typeof configMap.data?.['slabcast.conf'] === 'string' &&
    mounts.config?.mountPath === '/etc/slabcast/slabcast.conf',
    `${label}: the configuration file comes from ConfigMap ${volumes.config?.configMap?.name}`);
  const conf = configMap?.data?.['slabcast.conf'] || '';
  check(/token-file\s*=\s*"\/etc\/slabcast\/token\/token"/.test(conf) && volumes.token?.secret?.secretName === 'slabcast-token' &&
    mounts.token?.mountPath === '/etc/slabcast/token', `${label}: the token comes from Secret slabcast-token`);
  const pvc = byKind(objects, 'PersistentVolumeClaim').find((p) => p.metadata.name === volumes.catalog?.persistentVolumeClaim?.claimName);
  check(!!pvc && mounts.catalog?.readOnly === true && new RegExp(`catalog\\s*=\\s*"${mounts.catalog?.mountPath}"`).test(conf),
    `${label}: the catalogue is a read-only volume (PVC ${pvc?.metadata.name}) at the config's catalog`);
  check(pod.metadata.annotations?.['prometheus.io/scrape'] === 'true' && pod.metadata.annotations?.['prometheus.io/path'] === '/metrics' &&
    Number(pod.metadata.annotations?.['prometheus.io/port']) === container.ports[0].containerPort,
    `${label}: Prometheus scrapes /metrics on the container's port (pod annotations)`);
  check(pod.spec.securityContext?.runAsNonRoot === true && container.securityContext?.allowPrivilegeEscalation === false,
    `${label}: runs as non-root without privilege escalation`);

  const [service] = byKind(objects, 'Service');
  const selects = (selector) => Object.entries(selector || {}).every(([k, v]) => pod.metadata.labels?.[k] === v);
  check(!!service && selects(service.spec.selector), `${label}: the Service selects the pods`);
  const ingresses = byKind(objects, 'Ingress');
  const stream = ingresses.find((i) => i.spec.rules.some((r) => r.http.paths.some((p) => p.path === '/stream')));
  const a = stream?.metadata.annotations || {};
  check(a['nginx.ingress.kubernetes.io/upstream-hash-by'] === '$arg_volume', `${label}: the /stream Ingress hashes by $arg_volume`);
  check(Number(a['nginx.ingress.kubernetes.io/proxy-read-timeout']) >= 3600 &&
    Number(a['nginx.ingress.kubernetes.io/proxy-send-timeout']) >= 3600, `${label}: websocket timeouts of at least an hour`);
  check(stream?.spec.ingressClassName === 'nginx', `${label}: for ingress-nginx`);
  const pages = ingresses.find((i) => i !== stream);
  check(!!pages && !pages.metadata.annotations?.['nginx.ingress.kubernetes.io/upstream-hash-by'],
    `${label}: / is balanced ordinarily (another Ingress, no hash)`);
  const [pdb] = byKind(objects, 'PodDisruptionBudget');
  check(!!pdb && selects(pdb.spec.selector.matchLabels), `${label}: a PodDisruptionBudget over the pods`);
  const [hpa] = byKind(objects, 'HorizontalPodAutoscaler');
  const metric = hpa?.spec.metrics?.[0];
  check(hpa?.apiVersion === 'autoscaling/v2' && hpa.spec.scaleTargetRef.name === deployment.metadata.name &&
    metric?.type === 'Pods' && /render_busy/.test(metric.pods.metric.name),
    `${label}: an autoscaling/v2 HPA on the Pods metric ${metric?.pods?.metric?.name}`);
}

const overlays = [
  ['overlays/cpu', { gpu: false }],
  ['overlays/gpu', { gpu: true }],
];
for (const [dir, expect] of overlays) {
  const objects = kustomize(join(k8s, dir));
  console.log(`# kubectl kustomize deploy/k8s/${dir}: ${objects.length} objects`);
  for (const o of objects) await validateObject(o, dir);
  checkOverlay(dir, objects, expect);
}

// The Prometheus Operator component, on the CPU overlay: a throwaway kustomization outside the repo.
const scratch = mkdtempSync(join(tmpdir(), 'slabcast-k8s-'));
try {
  writeFileSync(join(scratch, 'kustomization.yaml'),
    `resources:\n  - ${relative(scratch, join(k8s, 'overlays/cpu'))}\ncomponents:\n  - ${relative(scratch, join(k8s, 'components/prometheus-operator'))}\n`);
  const objects = kustomize(scratch);
  console.log(`# overlays/cpu + components/prometheus-operator: ${objects.length} objects`);
  const monitors = byKind(objects, 'PodMonitor');
  check(monitors.length === 1, 'the component adds one PodMonitor');
  for (const o of monitors) await validateObject(o, 'components/prometheus-operator');
  const pod = byKind(objects, 'Deployment')[0]?.spec.template;
  const selected = Object.entries(monitors[0]?.spec.selector.matchLabels || {}).every(([k, v]) => pod?.metadata.labels?.[k] === v);
  check(selected && monitors[0]?.spec.podMetricsEndpoints?.[0]?.port === 'http', 'the PodMonitor selects the pods and scrapes port http');
  const auth = monitors[0]?.spec.podMetricsEndpoints?.[0]?.authorization;
  check(auth?.type === 'Bearer' && auth?.credentials?.name === 'slabcast-token' && auth?.credentials?.key === 'metrics-token',
    'the PodMonitor sends the metrics token from Secret slabcast-token as a bearer token');
} finally {
  rmSync(scratch, { recursive: true, force: true });
}

// Unknown fields: one tsc run over every object, typed as its kind's interface, and over a known-bad
// Deployment (a misspelt field), which must be the only file with errors.
function typeScriptFile(objects) {
  const lines = [];
  objects.forEach(([, o], i) => {
    lines.push(`import type { I${o.kind} as T${i} } from "${modelModule(o.apiVersion)}/${o.kind}";`);
    lines.push(`export const o${i}: T${i} = ${JSON.stringify(o)};`);
  });
  return lines.join('\n') + '\n';
}
const stamp = `${process.pid}-${Date.now()}`;
const goodFile = join(here, `.strict-${stamp}.ts`);
const badFile = join(here, `.strict-bad-${stamp}.ts`);
const misspelt = { apiVersion: 'apps/v1', kind: 'Deployment', metadata: { name: 'typo' },
  spec: { selector: {}, template: { spec: { containers: [{ name: 'c', readinesProbe: { httpGet: { path: '/readyz', port: 1 } } }] } } } };
try {
  writeFileSync(goodFile, typeScriptFile(typed));
  writeFileSync(badFile, typeScriptFile([['bad', misspelt]]));
  const tsc = spawnSync(process.execPath, [join(here, 'node_modules', 'typescript', 'bin', 'tsc'), '--noEmit', '--strict',
    '--module', 'nodenext', '--moduleResolution', 'nodenext', '--skipLibCheck', goodFile, badFile],
  { cwd: here, encoding: 'utf8', timeout: 180000 });
  const out = `${tsc.stdout}${tsc.stderr}`;
  const goodErrors = out.split('\n').filter((l) => l.includes(`.strict-${stamp}.ts`));
  const badErrors = out.split('\n').filter((l) => l.includes(`.strict-bad-${stamp}.ts`));
  for (const line of goodErrors) console.log(`  ${line}`);
  check(tsc.status !== null && goodErrors.length === 0,
    `no unknown or mistyped field in the ${typed.length} objects (tsc over the models' types)`);
  check(badErrors.some((l) => /readinesProbe/.test(l)), 'a misspelt readinesProbe is refused (the type check can fail)');
} finally {
  rmSync(goodFile, { force: true });
  rmSync(badFile, { force: true });
}

// The validator must be able to fail: a broken object is refused.
const { Deployment } = await import('kubernetes-models/apps/v1');
let refused = false;
try {
  new Deployment({ metadata: { name: 'broken' }, spec: { template: { spec: { containers: [{ name: 'c', ports: [{ containerPort: 'http' }] }] } } } }).validate();
} catch {
  refused = true;
}
check(refused, 'a Deployment without a selector and with a string containerPort is refused (the validator can fail)');

console.log(`${checks - failures} passed, ${failures} failed`);
process.exit(failures ? 1 : 0);
