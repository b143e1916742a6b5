// Starts slabcast-server on 127.0.0.1 with --port 0 (or a given port, to restart one) and resolves with the port once its readiness
// line arrives (never a sleep); rejects after the timeout. stop() sends SIGTERM and waits.
import { spawn } from 'node:child_process';

export function startServer(serverPath, args, timeoutMs = 60000, port = 0) {
  return new Promise((resolve, reject) => {
    const child = spawn(serverPath, ['--port', String(port), '--bind', '127.0.0.1', ...args], {
      stdio: ['ignore', 'pipe', 'pipe'],
    });
    let out = '';
    let err = '';
    const timer = setTimeout(() => {
      child.kill('SIGKILL');
      reject(new Error(`slabcast-server did not print its readiness line in ${timeoutMs} ms:\n${out}\n${err}`));
    }, timeoutMs);
    child.stderr.on('data', (d) => (err += d));
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/ready port=(\d+)/);
      if (m) {
        clearTimeout(timer);
        resolve({
          port: Number(m[1]),
          stderr: () => err,
          stop: () =>
            new Promise((done) => {
              if (child.exitCode !== null) return done(child.exitCode);
              child.once('exit', (code) => done(code));
              child.kill('SIGTERM');
            }),
        });
      }
    });
    child.on('error', (e) => {
      clearTimeout(timer);
      reject(e);
    });
    child.on('exit', (code) => {
      clearTimeout(timer);
      reject(new Error(`slabcast-server exited with ${code} before it was ready:\n${err}`));
    });
  });
}
