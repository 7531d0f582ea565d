# Every load's mass m, from 2 to 40 slug [slug] (m/M = 0.012 to 0.24 with M = a).
label: load_mass
m: {start: 2.0, stop: 40.0, num: 20}
