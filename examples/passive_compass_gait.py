"""The passive compass gait (Goswami et al. 1998) on its slope: limit cycle,
period and eigenvalues of the return map.

Run: python examples/passive_compass_gait.py
"""

import discwalker as dw

cycle = dw.find_passive_cycle(dw.load_robot("compass_gait"))
print(cycle)
print("eigenvalues:", cycle.eigenvalues)
