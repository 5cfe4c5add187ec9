"""motorloop.synth"""
