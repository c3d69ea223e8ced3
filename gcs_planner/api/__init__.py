"""The public Python API's implementation; its names are re-exported from `gcs_planner` itself
(`gcs_planner.plan`, `gcs_planner.connect`, ...; docs/api.md):

    import gcs_planner as gp
    scenario = gp.load_scenario()                       # or gp.Scenario.from_dict({...})
    result = gp.plan(scenario, gp.PlanOptions(seed=1))  # path, cost, violations, mission
    gp.write_plan(result, "out/default")                # the plan folder, atomically
    with gp.connect("udpout:127.0.0.1:14550") as vehicle:
        vehicle.upload(result.mission, scenario=scenario, verify=True)

One module per job: `scenarios`, `planner` (plan, write the folder), `checking` (a path, a
mission), `gate` (refuse unless forced), `vehicle` (connect, upload, download, clear, fly),
`terrain` (serve the vehicle terrain from the DEM). The command line calls these and prints; the
layers below never import this package. This file imports nothing, so a CLI verb loads only the
part it calls.
"""
