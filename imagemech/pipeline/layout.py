"""Where every file of a run lives. One place, so rules, steps and the report agree.

    RESULTS/images/NAME.png                         generated pictures
    RESULTS/scenes/S/segment/                       image scenes: phase labels, segmentation figure
    RESULTS/scenes/S/model/                         data file, springs sidecar, metadata, model figure
    RESULTS/scenes/S/scene.json                     the imagemech Scene both engines run
    RESULTS/scenes/S/culsm/, lammps/                thermo.csv, final.data, dumps/, run.json
    RESULTS/scenes/S/properties/, compare/, fields/, oscillator/
    RESULTS/bench/, sweep/, provenance.json, report/
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Layout:
    results: str

    def image(self, name: str = "{image}", ext: str = "png") -> str:
        return f"{self.results}/images/{name}.{ext}"

    def scene_dir(self, scene: str = "{scene}") -> str:
        return f"{self.results}/scenes/{scene}"

    def segment(self, what: str, scene: str = "{scene}") -> str:
        """what: phases.png (labels), segmentation.png (figure), segment.json."""
        return f"{self.scene_dir(scene)}/segment/{what}"

    def model(self, what: str, scene: str = "{scene}") -> str:
        """what: model.data, model.springs.json, model.meta.json, phases.png, model.png."""
        return f"{self.scene_dir(scene)}/model/{what}"

    def scene_json(self, scene: str = "{scene}") -> str:
        return f"{self.scene_dir(scene)}/scene.json"

    def run(self, engine: str, what: str, scene: str = "{scene}") -> str:
        """engine: culsm or lammps; what: thermo.csv, final.data, dumps, run.json."""
        return f"{self.scene_dir(scene)}/{engine}/{what}"

    def stage(self, stage: str, what: str, scene: str = "{scene}") -> str:
        """stage: properties, compare, fields, oscillator."""
        return f"{self.scene_dir(scene)}/{stage}/{what}"

    def bench(self, what: str) -> str:
        return f"{self.results}/bench/{what}"

    def sweep(self, what: str) -> str:
        return f"{self.results}/sweep/{what}"

    @property
    def provenance(self) -> str:
        return f"{self.results}/provenance.json"

    def report(self, what: str) -> str:
        return f"{self.results}/report/{what}"
