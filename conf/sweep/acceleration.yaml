# The loads' acceleration along the deck, from a gentle to a hard catapult stroke [ft/s^2].
label: acceleration
a: {start: 5.0, stop: 40.0, num: 36}
