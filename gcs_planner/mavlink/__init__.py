"""MAVLink: the ground side (`link`) and the mocked vehicle (`vehicle`)."""
