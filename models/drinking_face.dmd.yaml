# The drinking scene with the articulated user (seated_user_articulated.sdf: the head on PD
# slides) for the face tracker: otherwise drinking.dmd.yaml.
directives:
- add_directives:
    file: package://assistive_drake/drinking_table.dmd.yaml
- add_model:
    name: seated_user
    file: package://assistive_drake/seated_user_articulated.sdf
- add_weld:
    parent: user_seat
    child: seated_user::user_body
- add_directives:
    file: package://assistive_drake/drinking_bottle.dmd.yaml
