# Compares two run_all.sh output folders file by file: JSON without timings and paths, stderr
# without durations and rates, everything else byte for byte. Prints the files that differ.
# usage: python3 scripts/regress/compare.py OUT_BEFORE OUT_AFTER
import json, sys, os, re
a, b = sys.argv[1], sys.argv[2]
def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if not re.search(r'time|second|per_s|wall|machine|host|date|build_s|path|scene$|mesh$|cpu', k)}
    if isinstance(o, list): return [strip(v) for v in o]
    return o
bad = 0; n = 0
for root, _, files in os.walk(a):
    for f in files:
        pa = os.path.join(root, f); pb = os.path.join(b, os.path.relpath(pa, a))
        if f.endswith(('.stdout', '.lock')): continue
        n += 1
        if not os.path.exists(pb): print("missing", pb); bad += 1; continue
        if f.endswith('.json'):
            ja, jb = strip(json.load(open(pa))), strip(json.load(open(pb)))
            if ja != jb:
                bad += 1; print("json differs", pa)
                for k in ja:
                    if ja.get(k) != jb.get(k): print("   ", k, str(ja.get(k))[:200], "|", str(jb.get(k))[:200])
        elif f.endswith('.stderr'):
            sa = re.sub(r'[0-9.]+ ?(s|ms|µs|samples/s)\b', 'T', open(pa, errors='replace').read())
            sb = re.sub(r'[0-9.]+ ?(s|ms|µs|samples/s)\b', 'T', open(pb, errors='replace').read())
            if sa != sb: bad += 1; print("stderr differs", pa)
        else:
            if open(pa,'rb').read() != open(pb,'rb').read(): bad += 1; print("differs", pa)
print(f"{n} files compared, {bad} differ")
