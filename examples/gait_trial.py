"""Write a synthetic walking trial in OpenSim's formats, for trying `jointload analyze`.

    python examples/gait_trial.py [FOLDER]          # default: gait_trial/
    jointload analyze --model lower_limb --kinematics FOLDER/ik.mot --grf FOLDER/grf.mot \\
        --plate 1=ground --muscles static-optimization -o FOLDER/loads.sto --plot FOLDER/loads.png

The trial is one 1.1 s stride of a 75 kg, 1.75 m subject (jointload.synthetic): closed-form
curves shaped after the usual adult walking pattern, not a measurement. ik.mot holds the
gait2392 coordinates in degrees at 100 Hz with 0.3 deg of noise (0.3 mm on the pelvis), as
an inverse-kinematics result would; grf.mot the two force plates at 1000 Hz (plate 1 under
the right foot), with the junk centre of pressure an unloaded plate reports.
"""

from __future__ import annotations

import sys

from jointload.synthetic import walking_trial


def main(folder: str = "gait_trial") -> None:
    ik, grf = walking_trial(noise_deg=0.3, seed=1).write(folder)
    print(f"wrote {ik} and {grf}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
