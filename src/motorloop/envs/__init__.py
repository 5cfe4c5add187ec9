"""motorloop.envs"""
