"""motorloop.train"""
