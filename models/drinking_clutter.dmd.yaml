# The clutter scene (issue 28): the drinking scene's table side and user (drinking.dmd.yaml
# without its bottle). Its objects (a bottle, a glass, a cup) come from the scenario's
# task.clutter, placed in a row from the trial's seed (tasks/clutter.py).
directives:
- add_directives:
    file: package://assistive_drake/drinking_table.dmd.yaml
- add_model:
    name: seated_user
    file: package://assistive_drake/seated_user.sdf
- add_weld:
    parent: user_seat
    child: seated_user::user_body
