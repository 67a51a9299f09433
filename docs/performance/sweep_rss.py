#!/usr/bin/env python3
"""VmRSS of `ballast sweep` at run 1 000, 5 000 and 10 000 (docs/robustness.md, worker reuse).
Usage: sweep_rss.py PATH/TO/ballast (run from the repository root)."""
import subprocess, sys, shutil, glob, time
b = sys.argv[1]
shutil.rmtree('/tmp/reuse-rss', ignore_errors=True)
p = subprocess.Popen([b, 'sweep', 'scenarios/paper-arm.toml', '--set', 'controller.kind="lqr"',
    '--set', 'sim.duration=0.05', '--sample', 'truth.payload.mass=uniform(0,0.2)', '--sample', 'truth.link_mass_scale=normal(1,0.05)',
    '--samples', '12000', '--jobs', '2', '--quiet', '--out', '/tmp/reuse-rss'], stdout=subprocess.DEVNULL)
marks = [1000, 5000, 10000]; got = {}
while p.poll() is None and marks:
    f = glob.glob('/tmp/reuse-rss/.partial-*/sweep.csv')
    if f:
        try:
            n = sum(1 for _ in open(f[0])) - 1
            if n >= marks[0]:
                rss = [l for l in open(f'/proc/{p.pid}/status') if l.startswith('VmRSS')][0].split()[1]
                got[marks.pop(0)] = (n, int(rss))
        except Exception as e:
            pass
    time.sleep(0.01)
p.wait()
print(b, got, 'ratio 10000/1000 = %.3f' % (got[10000][1] / got[1000][1]))
