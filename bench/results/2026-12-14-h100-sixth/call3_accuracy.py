"""Device: the accuracy study's CUDA rows of one scene, each engine run logged, with a timeout."""
import json, logging, shutil, sys, time
from pathlib import Path
for m in ("jsonschema", "snakemake", "cv2", "ovito", "lammps"):
    sys.modules.setdefault(m, None)
sys.path.insert(0, ".")
import imagemech.studies.engine as eng
from imagemech.analysis.tables import write_table
from imagemech.pipeline.scenes import load_analysis, load_scene
from imagemech.studies import accuracy
from imagemech.studies.config import accuracy_settings

out = Path(sys.argv[1]); binary = sys.argv[2]; names = sys.argv[3:]
log = open(out / "acc.log", "a", buffering=1)
orig = eng.run_culsm
hung = []
def logged(script, workdir, **kw):
    if kw.get("backend") == "cuda":
        kw["timeout_s"] = 20
    t0 = time.time()
    try:
        res = orig(script, workdir, **kw)
        log.write(f"{time.time() - t0:7.2f} s ok   {kw.get('backend')} {kw.get('extra_args')} {workdir}\n")
        return res
    except Exception as exc:
        log.write(f"{time.time() - t0:7.2f} s FAIL {kw.get('backend')} {kw.get('extra_args')} {workdir}: {str(exc)[:300]}\n")
        if not hung:
            hung.append(1)
            (out / "failed_script.txt").write_text(script)
        raise
eng.run_culsm = logged
acc = json.loads(Path(".gl/acc/settings.json").read_text())
acc.update(backends=["cuda"], threads=[1])
caps = eng.probe(binary)
log.write(f"caps {caps}\n")
for name in names:
    t0 = time.time()
    sj = f".gl/acc/{name}.scene.json"
    df, doc = accuracy.accuracy_scene(load_scene(sj), load_analysis(sj), accuracy_settings(acc), f"/tmp/acc_{name}", caps=caps)
    write_table(df, out / f"acc_{name}.csv")
    (out / f"acc_{name}.json").write_text(json.dumps(doc, indent=1, default=float))
    log.write(f"== {name} {len(df)} rows {int((df['status'] == 'ok').sum())} ok {time.time() - t0:.1f} s\n")
