# The autonomy spectrum on one participant (issue 28): every assistance — manual, the DLR
# skills, shared autonomy by goal inference (policy blending, hindsight optimisation) and
# the skills with either for the approach — in the clutter scene (a bottle, a glass and a
# cup in a row, placed from the seed) and the single-bottle drinking scene, with the dlr_s3
# participant's own intention (hmi: ideal: its steering and noise, without neurons and
# decoder: the goal inference was set up on that noise). The UCF-MANUS one-click and move
# suggestion are not in the task diagram yet.
#   assistive-drake study autonomy --workers 2     → out/autonomy/{summary.png,paper.md,...}
description: the autonomy spectrum (manual, skills, blend, hindsight, skills+blend, skills+hindsight) in clutter and alone
scenario: drinking_clutter
participant: dlr_s3
grid:
  assistance: [manual, skills, blend, hindsight, skills+blend, skills+hindsight]
  hmi: [ideal]
  scenario: [drinking_clutter, drinking]
trials_per_cell: 3
duration: 200.0
