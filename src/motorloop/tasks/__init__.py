"""motorloop.tasks"""
