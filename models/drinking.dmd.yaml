# The drinking scene: the table, the arm and hand at its side (drinking_table.dmd.yaml), the
# user seated across, rigid (seated_user.sdf), the bottle on the table (pick_place.dmd.yaml
# adds a glass).
directives:
- add_directives:
    file: package://assistive_drake/drinking_table.dmd.yaml
- add_model:
    name: seated_user
    file: package://assistive_drake/seated_user.sdf
- add_weld:
    parent: user_seat
    child: seated_user::user_body
- add_directives:
    file: package://assistive_drake/drinking_bottle.dmd.yaml
