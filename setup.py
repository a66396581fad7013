"""The wheel ships its kernels compiled (marine_formation/_shipped.py): ``build_py`` runs
``python -m marine_formation.precompile`` on the built package. Everything else is in pyproject.toml.

``MARINE_FORMATION_PRECOMPILE=0`` builds a wheel without them (its users compile on first use, as from an sdist
install without this step). Editable installs never compile here: ``make setup`` runs the command in the clone.
"""

import os
import subprocess
import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py


class BuildWithKernels(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False) or os.environ.get("MARINE_FORMATION_PRECOMPILE", "1") == "0":
            return
        built = Path(self.build_lib).resolve()
        source = Path(__file__).resolve().parent / "marine_formation" / "_kernels"
        # the built copy imported, compiled into its own _kernels (a clone's, if built for these sources, reused)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(built), os.environ.get("PYTHONPATH", "")]))
        subprocess.run([sys.executable, "-m", "marine_formation.precompile", "--out",
                        str(built / "marine_formation" / "_kernels"), "--reuse", str(source)],
                       check=True, env=env, cwd=str(built))


setup(cmdclass={"build_py": BuildWithKernels})
