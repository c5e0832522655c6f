# How much does the assistive planner help a participant with fewer good units? The drinking
# task (the main job's scenario) with and without assistance, for participants with 8, 15
# and 30 well-tuned units among their 96 channels (15: the shipped decoders' participant; the
# others are calibrated once per cell, 2-D and 3-D), 10 recording sessions each.
#   assistive-drake study drinking_units --workers 2     → out/drinking_units/
description: drinking task, assistance on/off x well-tuned units
scenario: drinking
grid:
  assistance: [true, false]
  n_tuned: [8, 15, 30]
trials_per_cell: 10
duration: 150.0
